// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// mcw eval ORIGINAL DECODED: distortion of a decoded sequence (either side may be an .mcw).
#include <cstdio>

#include "pipeline/mcw.h"
#include "service/cli/commands.h"
#include "service/cli/json.h"

namespace mcw::cli {
namespace {

struct EvalArgs {
  std::string original, decoded;
  InputOptions in;
  bool json = false;
};

int RunEval(const EvalArgs& a) {
  auto orig = OpenInput(a.original, a.in, false);
  if (!orig.ok()) return Fail(orig.status());
  InputOptions din = a.in;
  auto dec = OpenInput(a.decoded, din, false);
  if (!dec.ok()) return Fail(dec.status());
  auto m = Evaluate(**orig, **dec);
  if (!m.ok()) return Fail(m.status());
  if (a.json) {
    JsonObject j;
    j.Str("schema", "mcw.eval/1")
        .Str("original", a.original)
        .Str("decoded", a.decoded)
        .Int("vertices", m->vertices)
        .Int("frames", m->frames);
    j.Num("kg_percent", m->kg_percent).Num("sted_s", m->sted_s).Num("sted_t", m->sted_t);
    j.Num("max_error", m->max_error)
        .Num("max_error_relative", m->max_error_relative)
        .Num("rmse", m->rmse);
    j.Num("psnr_db", m->psnr_db)
        .Num("rmse_vertex", m->rmse_vertex)
        .Num("psnr_vertex_db", m->psnr_vertex_db);
    j.Num("bbox_diagonal", m->bbox_diagonal);
    std::printf("%s\n", j.str().c_str());
    return 0;
  }
  std::printf("%s vs %s: %u frames x %u vertices\n", a.decoded.c_str(), a.original.c_str(),
              m->frames, m->vertices);
  std::printf("  KG error   %.5f %%\n", m->kg_percent);
  std::printf("  STED_s     %.6f\n  STED_t     %.6f\n", m->sted_s, m->sted_t);
  std::printf("  max error  %.6g (%.5f %% of the bbox diagonal %.6g)\n", m->max_error,
              100 * m->max_error_relative, m->bbox_diagonal);
  std::printf("  RMSE       %.6g per coordinate, %.6g per vertex\n", m->rmse, m->rmse_vertex);
  std::printf("  PSNR       %.2f dB per coordinate, %.2f dB per vertex (peak: the bbox diagonal)\n",
              m->psnr_db, m->psnr_vertex_db);
  return 0;
}

}  // namespace

Runner AddEvalCommand(CLI::App& app) {
  auto a = std::make_shared<EvalArgs>();
  CLI::App* cmd = app.add_subcommand(
      "eval", "Measure KG, STED, max error, RMSE and PSNR of a decoded sequence");
  cmd->add_option("ORIGINAL", a->original, "The original sequence")->required();
  cmd->add_option("DECODED", a->decoded, "The decoded sequence (or an .mcw)")->required();
  a->in.Add(cmd);
  cmd->add_flag("--json", a->json, "Print the metrics as one JSON object");
  return [a] { return RunEval(*a); };
}

}  // namespace mcw::cli
