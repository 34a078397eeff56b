#pragma once
// PNG plots through gnuplot (Debian's gnuplot-nox, pngcairo terminal): the data go to a
// file beside the PNG, the script is generated, gnuplot is run once per figure.
#include <string>
#include <vector>

namespace aero {

struct PlotSeries {
  std::string label;  // "": no legend entry (the second line of a pair drawn alike)
  std::vector<double> x;
  std::vector<double> y;
  std::string style = "lines";  // gnuplot "with" clause: lines, points, impulses, steps
};

struct PlotPanel {
  std::string title;
  std::string xlabel;
  std::string ylabel;
  std::vector<PlotSeries> series;
};

// Panels stacked vertically in one PNG. Throws std::runtime_error when gnuplot is missing
// or fails (the message says how to install it).
void plot_png(const std::string& png_path, const std::string& title,
              const std::vector<PlotPanel>& panels, int width_px = 1000, int height_px = 0);

}  // namespace aero
