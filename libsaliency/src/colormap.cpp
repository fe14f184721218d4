#include <meshsal/colormap.h>
#include <meshsal/error.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

namespace meshsal {

ColorMap parse_colormap(const std::string& name) {
  if (name == "viridis") return ColorMap::Viridis;
  if (name == "magma") return ColorMap::Magma;
  if (name == "turbo") return ColorMap::Turbo;
  if (name == "gray" || name == "grey") return ColorMap::Gray;
  throw OptionError("unknown colour map '" + name + "' (viridis, magma, turbo, gray)");
}

const char* colormap_name(ColorMap m) {
  switch (m) {
    case ColorMap::Viridis: return "viridis";
    case ColorMap::Magma: return "magma";
    case ColorMap::Turbo: return "turbo";
    case ColorMap::Gray: return "gray";
  }
  return "?";
}

namespace {
// Degree-6 polynomial fits of matplotlib's viridis and magma (max error well under 1/255 of a
// channel), coefficients c0..c6 per channel.
constexpr double kViridis[7][3] = {
    {0.2777273272234177, 0.005407344544966578, 0.3340998053353061},
    {0.1050930431085774, 1.404613529898575, 1.384590162594685},
    {-0.3308618287255563, 0.214847559468213, 0.09509516302823659},
    {-4.634230498983486, -5.799100973351585, -19.33244095627987},
    {6.228269936347081, 14.17993336680509, 56.69055260068105},
    {4.776384997670288, -13.74514537774601, -65.35303263337234},
    {-5.435455855934631, 4.645852612178535, 26.3124352495832}};
constexpr double kMagma[7][3] = {
    {-0.002136485053939582, -0.000749655052795221, -0.005386127855323933},
    {0.2516605407371642, 0.6775232436837668, 2.494026599312351},
    {8.353717279216625, -3.577719514958484, 0.3144679030132573},
    {-27.66873308576866, 14.26473078096533, -13.64921318813922},
    {52.17613981234068, -27.94360607168351, 12.94416944238394},
    {-50.76852536473588, 29.04658282127291, 4.23415299384598},
    {18.65570506591883, -11.48977351997711, -5.601961508734096}};

std::uint8_t to_byte(double x) {
  return static_cast<std::uint8_t>(std::lround(std::clamp(x, 0.0, 1.0) * 255.0));
}

RGB poly(const double (&c)[7][3], double t) {
  RGB out{};
  for (int ch = 0; ch < 3; ++ch) {
    double v = 0;
    for (int k = 6; k >= 0; --k) v = v * t + c[k][ch];
    out[ch] = to_byte(v);
  }
  return out;
}

RGB hex(unsigned v) {
  return {static_cast<std::uint8_t>(v >> 16), static_cast<std::uint8_t>(v >> 8),
          static_cast<std::uint8_t>(v)};
}
// 20 well-separated colours (a categorical palette without grays, strong ones first).
const RGB kPalette[20] = {
    hex(0x1f77b4), hex(0xff7f0e), hex(0x2ca02c), hex(0xd62728), hex(0x9467bd),
    hex(0x8c564b), hex(0xe377c2), hex(0xbcbd22), hex(0x17becf), hex(0xffd700),
    hex(0xaec7e8), hex(0xffbb78), hex(0x98df8a), hex(0xff9896), hex(0xc5b0d5),
    hex(0xc49c94), hex(0xf7b6d2), hex(0xdbdb8d), hex(0x9edae5), hex(0x393b79)};
}  // namespace

RGB colormap(ColorMap m, double t) {
  if (std::isnan(t)) return {128, 128, 128};
  t = std::clamp(t, 0.0, 1.0);
  switch (m) {
    case ColorMap::Viridis: return poly(kViridis, t);
    case ColorMap::Magma: return poly(kMagma, t);
    case ColorMap::Turbo: {
      // Google's polynomial approximation of Turbo.
      const double r = 0.13572138 + t * (4.61539260 + t * (-42.66032258 + t * (132.13108234 + t * (-152.94239396 + t * 59.28637943))));
      const double g = 0.09140261 + t * (2.19418839 + t * (4.84296658 + t * (-14.18503333 + t * (4.27729857 + t * 2.82956604))));
      const double b = 0.10667330 + t * (12.64194608 + t * (-60.58204836 + t * (110.36276771 + t * (-89.90310912 + t * 27.34824973))));
      return {to_byte(r), to_byte(g), to_byte(b)};
    }
    case ColorMap::Gray: return {to_byte(t), to_byte(t), to_byte(t)};
  }
  return {0, 0, 0};
}

RGB categorical_color(int id) {
  if (id < 0) return {160, 160, 160};
  return kPalette[id % 20];
}

std::vector<RGB> distinct_id_colors(const std::vector<int>& ids,
                                    const std::vector<std::pair<int, int>>& edges) {
  int n = 0;
  for (int id : ids) n = std::max(n, id + 1);
  std::vector<std::set<int>> adj(n);
  for (auto [a, b] : edges) {
    const int ia = ids[a], ib = ids[b];
    if (ia >= 0 && ib >= 0 && ia != ib) adj[ia].insert(ib), adj[ib].insert(ia);
  }
  std::vector<int> slot(n, -1), use(20, 0);
  for (int id = 0; id < n; ++id) {
    std::vector<char> taken(20, 0);
    for (int nb : adj[id])
      if (slot[nb] >= 0) taken[slot[nb]] = 1;
    int best = -1;
    for (int c = 0; c < 20; ++c)
      if (!taken[c] && (best < 0 || use[c] < use[best])) best = c;
    if (best < 0) best = id % 20;  // more than 20 neighbours: accept a repeat
    slot[id] = best;
    ++use[best];
  }
  std::vector<RGB> out(n);
  for (int id = 0; id < n; ++id) out[id] = kPalette[slot[id]];
  return out;
}

}  // namespace meshsal
