// motif view: one self-contained HTML page to watch a movement in 3-D (three.js, offline).
#include "model/error.h"
#include "service/cli/command.h"
#include "service/viewer/page.h"
#include "service/viewer/view_data.h"

#include <cstdio>
#include <fstream>

namespace motif::cli {
namespace {

struct ViewCliOptions {
  std::string input;
  std::string output;
  viewer::ViewOptions view;
  bool quiet = false;
};

int RunView(const ViewCliOptions& o) {
  if (o.view.max_frames < 2) throw InputError("--max-frames: expected at least 2, got " + std::to_string(o.view.max_frames));
  if (!(o.view.max_rate > 0)) throw InputError("--max-rate: expected a rate > 0 frames per second");
  const nlohmann::json data = viewer::BuildViewData(o.input, o.view);
  const std::string page = viewer::RenderPage(data);
  std::ofstream out(o.output, std::ios::binary);
  if (!out) throw InputError("-o: cannot write '" + o.output + "'");
  out << page;
  out.close();
  if (!out) throw InputError("-o: writing '" + o.output + "' failed");
  for (const auto& w : data["warnings"]) std::fprintf(stderr, "motif view: warning: %s\n", w.get<std::string>().c_str());
  if (!o.quiet) {
    const auto& d = data["decimation"];
    std::printf("view      %s\n", o.output.c_str());
    std::printf("size      %.1f KiB (three.js included)\n", page.size() / 1024.0);
    std::printf("bodies    %zu, frames %d of %d, task samples %d\n", data["bodies"].size(), d["frames"].get<int>(),
                d["input_frames"].get<int>(), d["task_samples"].get<int>());
  }
  return 0;
}

Runner Setup(CLI::App& app) {
  auto o = std::make_shared<ViewCliOptions>();
  app.add_option("input", o->input, "a motif solve result (JSON), or a folder holding one")->required();
  app.add_option("-o,--output", o->output, "HTML file to write (self-contained, opens offline)")->required();
  app.add_option("--request", o->view.request,
                 "request the result was solved from (default: the shipped request of the result's name)");
  app.add_option("--max-frames", o->view.max_frames, "keep at most this many frames (default 1500)");
  app.add_option("--max-rate", o->view.max_rate, "keep at most this many frames per second of movement (default 60)");
  app.add_flag("-q,--quiet", o->quiet, "print nothing on success");
  app.footer("Exit status: 0 page written, 2 invalid input.");
  return [o] { return RunView(*o); };
}

MOTIF_COMMAND("view", "write a self-contained HTML page that shows a movement in 3-D (three.js)", Setup);

}  // namespace
}  // namespace motif::cli
