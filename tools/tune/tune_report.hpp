#pragma once
// snake3 tune's report (docs/tuner.md): the summary table of the top feasible candidates, the
// CSV of every evaluation, and the small formatting helpers cmd_tune.cpp's lines share.
#include <cstdio>
#include <string>
#include <vector>

#include "snake3/config/config.hpp"
#include "tune/tune.hpp"

namespace snake3::app {

// "42s" or "3m05s".
[[nodiscard]] std::string duration_text(double s);
[[nodiscard]] double max_of(const std::vector<double>& v);
// "105.3 mm/s" or "cost of transport 0.812", as the objective reads.
[[nodiscard]] std::string figure_of_merit(const TuneEvaluation& e, TuneObjective o);
// Every evaluation, one row each, for `joints` joints (docs/tuner.md lists the columns).
void write_csv(const TuneResult& r, std::FILE* f, int joints);
// The feasible candidates' indices, best first (ties: the earlier evaluation).
[[nodiscard]] std::vector<std::size_t> ranking(const TuneResult& r);
// The top 5 distinct feasible gaits with their speed, loads per joint and margins.
[[nodiscard]] std::string table(const TuneResult& r, const config::Config& cfg);
// Exit 4's sentence: which limit binds everywhere (only when the planner's survey of the box
// found it broken at every point), else the one broken most often, and the closest candidate.
[[nodiscard]] std::string no_feasible_message(const TuneResult& r);
// The chosen gait's figures on each body (robust; "" for one body), the worst marked *.
[[nodiscard]] std::string body_spread(const TuneResult& r, const TuneEvaluation& e);

}  // namespace snake3::app
