#include "aero/util/plot.h"

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <stdexcept>

#include "aero/util/output_file.h"

namespace aero {
namespace {

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

}  // namespace

void plot_png(const std::string& png_path, const std::string& title,
              const std::vector<PlotPanel>& panels, int width_px, int height_px) {
  if (panels.empty()) throw std::runtime_error("plot_png: no panels for " + png_path);
  if (height_px <= 0) height_px = 260 * static_cast<int>(panels.size()) + 60;
  const std::string data_path = png_path + ".dat";
  const std::string script_path = png_path + ".gp";
  std::ofstream data = open_output(data_path);
  data.precision(9);
  int block = 0;
  std::ofstream gp = open_output(script_path);
  gp << "set terminal pngcairo size " << width_px << "," << height_px << " font 'Sans,9'\n"
     << "set output " << quoted(png_path) << "\n"
     << "set multiplot layout " << panels.size() << ",1 title " << quoted(title) << "\n"
     << "set grid\nset key outside right\n"
     // Names keep their underscores (enhanced text reads them as subscripts).
     << "set termoption noenhanced\n"
     // The same margins in every panel, so their time axes line up.
     << "set lmargin at screen 0.09\nset rmargin at screen 0.80\n"
     // Room above and below the data: a line at a limit (a ±60° command) is not the frame.
     << "set offsets 0, 0, graph 0.06, graph 0.06\n"
     // Colours far apart, in the order series are usually given (measured, baseline, final).
     << "set linetype 1 lc rgb '#1f77b4' lw 1.5\nset linetype 2 lc rgb '#d62728' lw 1.5\n"
     << "set linetype 3 lc rgb '#2ca02c' lw 1.5\nset linetype 4 lc rgb '#ff7f0e' lw 1.5\n"
     << "set linetype 5 lc rgb '#9467bd' lw 1.5\nset linetype 6 lc rgb '#8c564b' lw 1.5\n"
     << "set linetype 7 lc rgb '#17becf' lw 1.5\nset linetype 8 lc rgb '#7f7f7f' lw 1.5\n"
     << "set linetype cycle 8\n";
  for (const PlotPanel& panel : panels) {
    gp << "set title " << quoted(panel.title) << "\nset xlabel " << quoted(panel.xlabel)
       << "\nset ylabel " << quoted(panel.ylabel) << "\nplot ";
    for (std::size_t s = 0; s < panel.series.size(); ++s) {
      const PlotSeries& series = panel.series[s];
      for (std::size_t i = 0; i < series.x.size() && i < series.y.size(); ++i) {
        data << series.x[i] << " " << series.y[i] << "\n";
      }
      data << "\n\n";
      gp << (s ? ", " : "") << quoted(data_path) << " index " << block++ << " with " << series.style
         << (series.label.empty() ? std::string(" notitle") : " title " + quoted(series.label));
    }
    gp << "\n";
  }
  gp << "unset multiplot\n";
  data.close();
  gp.close();
  const std::string cmd = "gnuplot " + quoted(script_path) + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  if (pipe == nullptr) throw std::runtime_error("plot_png: cannot run gnuplot");
  std::string output;
  char buf[256];
  while (fgets(buf, sizeof buf, pipe)) output += buf;
  const int rc = pclose(pipe);
  if (rc != 0) {
    throw std::runtime_error("plot_png: gnuplot failed for " + png_path +
                             " (install it with tools/aero setup): " + output);
  }
  std::remove(script_path.c_str());
  std::remove(data_path.c_str());
}

}  // namespace aero
