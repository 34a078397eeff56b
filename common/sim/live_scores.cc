#include "aero/sim/live_scores.h"

namespace aero {

LiveScores::LiveScores(std::vector<std::string> controllers, double period_s)
    : controllers_(std::move(controllers)), period_s_(period_s) {
  for (const auto& id : controllers_) scores_[id];
}

void LiveScores::set_predictor(const std::string& id, std::unique_ptr<ShadowPredictor> predictor) {
  if (scores_.count(id)) predictors_[id] = std::move(predictor);
}

LiveScores::Pending* LiveScores::pending(std::uint64_t k) {
  if (k < next_k_) return nullptr;
  newest_k_ = std::max(newest_k_.value_or(k), k);
  Pending& p = pending_[k];
  p.period.k = k;
  return &p;
}

void LiveScores::add_sensors(std::uint64_t k, std::int64_t t_ns,
                             const std::optional<StateVector>& truth) {
  Pending* p = pending(k);
  if (p == nullptr) return;
  p->period.t_ns = t_ns;
  p->period.truth = truth;
  p->has_sensors = true;
}

void LiveScores::add_state(std::uint64_t k, const StateVector& x_estimate,
                           const InputVector& applied_prev_v) {
  Pending* p = pending(k);
  if (p == nullptr) return;
  p->period.estimate = x_estimate;
  p->applied_prev_v = applied_prev_v;
}

void LiveScores::add_command(const std::string& id, std::uint64_t k, const InputVector& u_v) {
  Pending* p = pending(k);
  if (p == nullptr || !scores_.count(id)) return;
  p->period.commands_v[id] = u_v;
}

void LiveScores::add_applied(std::uint64_t k, const std::string& from, const InputVector& u_v) {
  Pending* p = pending(k);
  if (p == nullptr) return;
  p->period.applied_v = u_v;
  p->period.applied_from = from;
}

void LiveScores::take_settled(const std::function<void(const LivePeriod&)>& on_period) {
  while (!pending_.empty() && newest_k_ && pending_.begin()->first + kSettlePeriods <= *newest_k_) {
    auto it = pending_.begin();
    take(it->second);
    on_period(it->second.period);
    next_k_ = it->first + 1;
    pending_.erase(it);
  }
}

void LiveScores::take(Pending& p) {
  LivePeriod& m = p.period;
  if (!first_k_) first_k_ = m.k;
  ++taken_;
  // Without its sensors sample the period's plant time is unknown: the nominal one.
  if (!p.has_sensors)
    m.t_ns = static_cast<std::int64_t>(static_cast<double>(m.k) * period_s_ * 1e9);
  if (has_schedule()) {
    m.reference = schedule_.at(m.t_ns);
    if (m.truth) pi_.add(m.reference, (*m.truth)(0), (*m.truth)(1), period_s_);
  }
  for (auto& [id, score] : scores_) {
    const auto cmd = m.commands_v.find(id);
    if (cmd != m.commands_v.end()) ++score.commands;
    if (m.applied_v && m.applied_from == id) ++score.periods_in_charge;
    if (m.applied_v && m.applied_from != id && cmd != m.commands_v.end()) {
      score.difference.add(cmd->second, *m.applied_v);
    }
    const auto predictor = predictors_.find(id);
    if (predictor != predictors_.end() && m.estimate) {
      // As the recorder does: the fork starts from the truth where there is one (simulation).
      predictor->second->observe(m.k, m.t_ns, *m.estimate, m.truth.value_or(*m.estimate),
                                 p.applied_prev_v.value_or(InputVector::Zero()));
      score.predicted_pi = predictor->second->predicted_pi();
    }
  }
}

std::optional<double> LiveScores::performance_index() const {
  if (pi_.samples() == 0) return std::nullopt;
  return pi_.value();
}

}  // namespace aero
