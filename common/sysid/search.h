#pragma once
// The search for what the declared model lacks: forward selection over the model's library of
// parts (fit_params.h), one part a round, judged on selection sets (every record's estimation
// part split once more: the fits see the first part, the second judges them), so a record's
// held-out part is never used to choose. Two ways to screen the candidates, over the same
// parts, fitter and judgement:
//   free run        each candidate warm-started from the current fit (two LM iterations),
//                   fitted on to its optimum when promising; a delay by its profile;
//   equation error  each candidate's equation-error fit (the model's accelerations at the
//                   measured states against the measured ones: no integration) ranks them; in
//                   that order the significant ones are fitted by free runs and judged.
// A part is added when BIC on the selection's estimation part falls, the angles' validation
// cost falls by min_validation_gain and its values are physical; of those, the one with the
// lowest validation cost.
#include <string>
#include <vector>

#include "aero/sysid/fit.h"
#include "aero/sysid/identify.h"

namespace aero::sysid {

struct SearchResult {
  FitResult fit;  // the structure chosen, fitted on the selection sets
  std::vector<PartDecision> decisions;
  std::vector<std::string> parts;  // added, in order
};

SearchResult search_parts(const FitResult& declared_fit, const PlantParams& declared,
                          const std::vector<FitSet>& selection, const SysidOptions& options,
                          SearchStrategy strategy);

}  // namespace aero::sysid
