// Candidate contacts per grasp frame, compiled (candidates.py: near_batch, eligible).
//
// near_in_frames: the object samples near a frame position (their fingertip centres and
// normals, object frame) moved to the hand frame of every orientation at that position,
// frame after frame, and in the reach model those outside every finger's reach dropped
// (the union of the reach maps, a covering grid). Rows are points (x R: the numpy code's
// convention); entries come out frame-major, in sample order.
// FingerSeeds: each candidate tip centre (hand root frame, m) looks up its reach-map seed in the
// finger's covering grid (base/voxels.py's CoveringGrid: grown to hold every point the
// search asks, so no clamping), and is kept where it has one and the force axis at the
// seed is within the pre-screen's angle of the inverted sample normal. The arithmetic is
// numpy's, step for step: (point - origin) * (1 / voxel) truncated to cells, and the
// cosine summed as numpy's einsum sums three products (x0 y0 + x2 y2, then + x1 y1).
#include <boost/python.hpp>
#include <eigenpy/eigenpy.hpp>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace bp = boost::python;

using Rows3 = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
using Indices = Eigen::Matrix<int64_t, Eigen::Dynamic, 1>;
using Cells = Eigen::Matrix<int32_t, Eigen::Dynamic, 1>;
using Mask = Eigen::Matrix<uint8_t, Eigen::Dynamic, 1>;
using Rows9 = Eigen::Matrix<double, Eigen::Dynamic, 9, Eigen::RowMajor>;

// Points (K,3; m) to flat cells of a covering grid, (p - origin) * (1 / voxel) truncated.
struct Cells3 {
  Eigen::Vector3d origin;
  double inverse;
  int64_t stride_x, stride_y, size;

  int64_t cell(double x, double y, double z) const {
    const int64_t i = static_cast<int64_t>((x - origin[0]) * inverse);
    const int64_t j = static_cast<int64_t>((y - origin[1]) * inverse);
    const int64_t k = static_cast<int64_t>((z - origin[2]) * inverse);
    const int64_t c = i * stride_x + j * stride_y + k;
    if (c < 0 || c >= size) {
      throw std::out_of_range("candidates: a point beyond the covering grid");
    }
    return c;
  }
};

Cells3 cells(const Eigen::Vector3d& origin, double voxel, int64_t stride_x, int64_t stride_y,
             int64_t size, const char* what) {
  if (!(voxel > 0.0) || stride_x <= 0 || stride_y <= 0 || size == 0) {
    throw std::invalid_argument(std::string(what) +
                                ": the grid needs a positive voxel and strides");
  }
  return Cells3{origin, 1.0 / voxel, stride_x, stride_y, size};
}

// One bit a grid cell: millions of cells, looked up in no order, stay in the cache (the
// byte and int grids' look-ups were memory-bound).
class Bits {
 public:
  // The cells of values (C order) where set(value) holds.
  template <typename Values, typename Set>
  Bits(const Values& values, Set set) : words_((values.size() + 63) / 64, 0) {
    for (Eigen::Index i = 0; i < values.size(); ++i) {
      if (set(values[i])) words_[i >> 6] |= uint64_t{1} << (i & 63);
    }
  }

  bool operator[](int64_t cell) const { return (words_[cell >> 6] >> (cell & 63)) & 1; }

 private:
  std::vector<uint64_t> words_;
};

// The union of the fingers' reach maps as a covering grid (true: some finger reaches).
class ReachUnion {
 public:
  ReachUnion(const Mask& values, const Eigen::Vector3d& origin, double voxel,
             int64_t stride_x, int64_t stride_y)
      : reached_(values, [](uint8_t v) { return v != 0; }),
        cells_(cells(origin, voxel, stride_x, stride_y, values.size(), "ReachUnion")) {}

  bool reached(double x, double y, double z) const { return reached_[cells_.cell(x, y, z)]; }

 private:
  Bits reached_;
  Cells3 cells_;
};

// (sample entries (K,), tip centres (K,3) and inverted normals (K,3) in the hand frame,
// frames (K,)) of the samples' centres and normals (n,3; object frame) in the frames
// rots (m, 9: row-major 3x3) and trans (m,3) at one position; union: a ReachUnion, or
// None to keep every entry (the sphere model).
bp::tuple near_in_frames(const Rows3& centres, const Rows3& normals, const Rows9& rots,
                         const Rows3& trans, bp::object union_grid) {
  const Eigen::Index n = centres.rows(), m = rots.rows();
  if (normals.rows() != n || trans.rows() != m) {
    throw std::invalid_argument("near_in_frames: the samples' or frames' arrays disagree");
  }
  const ReachUnion* reach = nullptr;
  if (!union_grid.is_none()) reach = bp::extract<const ReachUnion*>(union_grid);
  std::vector<int64_t> entry, frame;
  std::vector<double> local, inverted;
  for (Eigen::Index f = 0; f < m; ++f) {
    const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> r(rots.row(f).data());
    // t R, the frame's shift (numpy: einsum('mk,mkj->mj', trans, rots)).
    double shift[3];
    for (int j = 0; j < 3; ++j) {
      shift[j] = trans(f, 0) * r(0, j) + trans(f, 1) * r(1, j) + trans(f, 2) * r(2, j);
    }
    for (Eigen::Index i = 0; i < n; ++i) {
      double p[3];
      for (int j = 0; j < 3; ++j) {
        p[j] = (centres(i, 0) * r(0, j) + centres(i, 1) * r(1, j) + centres(i, 2) * r(2, j)) -
               shift[j];
      }
      if (reach != nullptr && !reach->reached(p[0], p[1], p[2])) continue;
      entry.push_back(i);
      frame.push_back(f);
      for (int j = 0; j < 3; ++j) {
        local.push_back(p[j]);
        inverted.push_back(
            -(normals(i, 0) * r(0, j) + normals(i, 1) * r(1, j) + normals(i, 2) * r(2, j)));
      }
    }
  }
  const Eigen::Index k = static_cast<Eigen::Index>(entry.size());
  return bp::make_tuple(Indices(Eigen::Map<const Indices>(entry.data(), k)),
                        Rows3(Eigen::Map<const Rows3>(local.data(), k, 3)),
                        Rows3(Eigen::Map<const Rows3>(inverted.data(), k, 3)),
                        Indices(Eigen::Map<const Indices>(frame.data(), k)));
}

// One finger's covering grid of reach-map seeds (-1: none) and the force axis per seed.
class FingerSeeds {
 public:
  FingerSeeds(const Cells& values, const Eigen::Vector3d& origin, double voxel,
              int64_t stride_x, int64_t stride_y, const Rows3& axes)
      : values_(values),
        occupied_(values, [](int32_t seed) { return seed >= 0; }),
        cells_(cells(origin, voxel, stride_x, stride_y, values.size(), "FingerSeeds")),
        axes_(axes) {
    if (values.size() && values.maxCoeff() >= axes.rows()) {
      throw std::invalid_argument("FingerSeeds: a seed is beyond the axes");
    }
  }

  // (kept entries, their seeds, their cosines) of candidate tip centres local (K,3) with
  // inverted sample normals (K,3; root frame): seed >= 0 and cosine >= min_cos.
  bp::tuple eligible(const Rows3& local, const Rows3& inverted, double min_cos) const {
    const Eigen::Index n = local.rows();
    if (inverted.rows() != n) {
      throw std::invalid_argument("FingerSeeds.eligible: local and inverted disagree");
    }
    std::vector<int64_t> keep, seeds;
    std::vector<double> cosines;
    for (Eigen::Index i = 0; i < n; ++i) {
      const int64_t cell = cells_.cell(local(i, 0), local(i, 1), local(i, 2));
      if (!occupied_[cell]) continue;  // no seed: most entries
      const int32_t seed = values_[cell];
      const double cos = (axes_(seed, 0) * inverted(i, 0) + axes_(seed, 2) * inverted(i, 2)) +
                         axes_(seed, 1) * inverted(i, 1);
      if (cos >= min_cos) {
        keep.push_back(i);
        seeds.push_back(seed);
        cosines.push_back(cos);
      }
    }
    const Eigen::Index m = static_cast<Eigen::Index>(keep.size());
    return bp::make_tuple(Indices(Eigen::Map<const Indices>(keep.data(), m)),
                          Indices(Eigen::Map<const Indices>(seeds.data(), m)),
                          Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(cosines.data(), m)));
  }

 private:
  Cells values_;
  Bits occupied_;  // whether a cell holds a seed
  Cells3 cells_;
  Rows3 axes_;
};

BOOST_PYTHON_MODULE(_candidates) {
  eigenpy::enableEigenPy();
  eigenpy::enableEigenPySpecific<Rows3>();
  eigenpy::enableEigenPySpecific<Rows9>();
  eigenpy::enableEigenPySpecific<Indices>();
  eigenpy::enableEigenPySpecific<Cells>();
  eigenpy::enableEigenPySpecific<Mask>();
  bp::class_<ReachUnion, boost::noncopyable>(
      "ReachUnion", "The fingers' reach maps' union as a covering grid (candidates.cpp).",
      bp::init<const Mask&, const Eigen::Vector3d&, double, int64_t, int64_t>(
          (bp::arg("values"), bp::arg("origin"), bp::arg("voxel"), bp::arg("stride_x"),
           bp::arg("stride_y"))));
  bp::def("near_in_frames", &near_in_frames,
          (bp::arg("centres"), bp::arg("normals"), bp::arg("rots"), bp::arg("trans"),
           bp::arg("union_grid")),
          "(entries, tip centres, inverted normals, frames) of samples in the frames.");
  bp::class_<FingerSeeds, boost::noncopyable>(
      "FingerSeeds", "One finger's covering grid of reach-map seeds (candidates.cpp).",
      bp::init<const Cells&, const Eigen::Vector3d&, double, int64_t, int64_t, const Rows3&>(
          (bp::arg("values"), bp::arg("origin"), bp::arg("voxel"), bp::arg("stride_x"),
           bp::arg("stride_y"), bp::arg("axes"))))
      .def("eligible", &FingerSeeds::eligible,
           (bp::arg("local"), bp::arg("inverted"), bp::arg("min_cos")),
           "(kept entries, seeds, cosines) of candidate tip centres (reach model).");
}
