// A finger's candidates in the reach model, compiled (candidates.py's eligible).
//
// Each candidate tip centre (hand root frame, m) looks up its reach-map seed in the
// finger's covering grid (base/voxels.py's CoveringGrid: grown to hold every point the
// search asks, so no clamping), and is kept where it has one and the force axis at the
// seed is within the pre-screen's angle of the inverted sample normal. The arithmetic is
// numpy's, step for step: (point - origin) * (1 / voxel) truncated to cells, and the
// cosine summed as numpy's einsum sums three products (x0 y0 + x2 y2, then + x1 y1).
#include <boost/python.hpp>
#include <eigenpy/eigenpy.hpp>

#include <cstdint>
#include <stdexcept>
#include <vector>

namespace bp = boost::python;

using Rows3 = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
using Indices = Eigen::Matrix<int64_t, Eigen::Dynamic, 1>;
using Cells = Eigen::Matrix<int32_t, Eigen::Dynamic, 1>;

// One finger's covering grid of reach-map seeds (-1: none) and the force axis per seed.
class FingerSeeds {
 public:
  FingerSeeds(const Cells& values, const Eigen::Vector3d& origin, double voxel,
              int64_t stride_x, int64_t stride_y, const Rows3& axes)
      : values_(values),
        origin_(origin),
        inverse_(1.0 / voxel),
        stride_x_(stride_x),
        stride_y_(stride_y),
        axes_(axes) {
    if (!(voxel > 0.0) || stride_x <= 0 || stride_y <= 0 || values.size() == 0) {
      throw std::invalid_argument("FingerSeeds: the grid needs a positive voxel and strides");
    }
    for (Eigen::Index i = 0; i < values.size(); ++i) {
      if (values[i] >= axes.rows()) {
        throw std::invalid_argument("FingerSeeds: a seed is beyond the axes");
      }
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
      const int64_t x = static_cast<int64_t>((local(i, 0) - origin_[0]) * inverse_);
      const int64_t y = static_cast<int64_t>((local(i, 1) - origin_[1]) * inverse_);
      const int64_t z = static_cast<int64_t>((local(i, 2) - origin_[2]) * inverse_);
      const int64_t cell = x * stride_x_ + y * stride_y_ + z;
      if (cell < 0 || cell >= values_.size()) {
        throw std::out_of_range("FingerSeeds.eligible: a point beyond the covering grid");
      }
      const int32_t seed = values_[cell];
      if (seed < 0) continue;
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
  Eigen::Vector3d origin_;
  double inverse_;
  int64_t stride_x_, stride_y_;
  Rows3 axes_;
};

BOOST_PYTHON_MODULE(_seeds) {
  eigenpy::enableEigenPy();
  eigenpy::enableEigenPySpecific<Rows3>();
  eigenpy::enableEigenPySpecific<Indices>();
  eigenpy::enableEigenPySpecific<Cells>();
  bp::class_<FingerSeeds, boost::noncopyable>(
      "FingerSeeds", "One finger's covering grid of reach-map seeds (seeds.cpp).",
      bp::init<const Cells&, const Eigen::Vector3d&, double, int64_t, int64_t, const Rows3&>(
          (bp::arg("values"), bp::arg("origin"), bp::arg("voxel"), bp::arg("stride_x"),
           bp::arg("stride_y"), bp::arg("axes"))))
      .def("eligible", &FingerSeeds::eligible,
           (bp::arg("local"), bp::arg("inverted"), bp::arg("min_cos")),
           "(kept entries, seeds, cosines) of candidate tip centres (reach model).");
}
