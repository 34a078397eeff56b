#pragma once
// The one validator of config meaning: every field of a loaded message against the rule its
// schema gives it (common/config/rules.proto), by reflection, so a loader cannot forget one.
#include <google/protobuf/descriptor.h>
#include <google/protobuf/message.h>

#include <string>

#include "aero/config/rules.pb.h"
#include "aero/config/text_proto.h"

namespace aero::config {

// Checks `message` (the whole file `file` parsed) and every block in it; the first field that
// breaks its rule fails through `file`: "path:line: field 'a.b[2]' is 240; must be in ...".
// A floating-point value that is not finite is refused whatever the rule.
void check_rules(const TextProtoFile& file, const google::protobuf::Message& message);

// The field's rule, or nullptr when its schema gives none.
const Rule* rule_of(const google::protobuf::FieldDescriptor& field);

// A number or a string, the kinds of field that must carry a rule (a bool, an enum or a
// block says its meaning by its type).
bool needs_rule(const google::protobuf::FieldDescriptor& field);

}  // namespace aero::config
