// The collider's enclosed-space test, compiled (collision.py: HandCollider._inside).
//
// Whether a collision shape's centre, placed by pinocchio in the query's GeometryData
// (hand root frame), lies in the space a closed part of the object encloses: moved to
// the object frame by the palm pose, looked up in the object's interior grid
// (ObjectModel.interior) as base/voxels.py's voxel_values does it: (p - origin) / voxel
// truncated, clamped onto the border cells (which are never enclosed). Metres.
#include <pinocchio/multibody.hpp>
#include <pinocchio/geometry.hpp>

#include <boost/python.hpp>
#include <eigenpy/eigenpy.hpp>

#include <algorithm>
#include <cstdint>
#include <stdexcept>

namespace bp = boost::python;
namespace pin = pinocchio;

using Indices = Eigen::Matrix<int64_t, Eigen::Dynamic, 1>;
using Mask = Eigen::Matrix<uint8_t, Eigen::Dynamic, 1>;

// An object's interior grid (C order, true: enclosed), for the collider's test.
class EnclosedSpace {
 public:
  EnclosedSpace(const Mask& values, const Indices& shape, const Eigen::Vector3d& origin,
                double voxel)
      : values_(values), origin_(origin), inverse_(1.0 / voxel) {
    if (shape.size() != 3 || shape.minCoeff() < 1 || !(voxel > 0.0) ||
        shape.prod() != values.size()) {
      throw std::invalid_argument("EnclosedSpace: the grid's values, shape and voxel disagree");
    }
    for (int i = 0; i < 3; ++i) shape_[i] = shape[i];
  }

  // Whether a shape of shapes (indices of geometry objects) has its centre, placed in
  // geometry_data, in the enclosed space; the hand at palm pose (rot, trans; object frame).
  bool holds(bp::object geometry_data, const Indices& shapes, const Eigen::Matrix3d& rot,
             const Eigen::Vector3d& trans) const {
    const pin::GeometryData& gdata = bp::extract<const pin::GeometryData&>(geometry_data);
    for (Eigen::Index s = 0; s < shapes.size(); ++s) {
      if (shapes[s] < 0 || shapes[s] >= static_cast<int64_t>(gdata.oMg.size())) {
        throw std::out_of_range("EnclosedSpace.holds: a shape beyond the geometry data");
      }
      const Eigen::Vector3d p = rot * gdata.oMg[shapes[s]].translation() + trans;
      int64_t cell[3];
      for (int i = 0; i < 3; ++i) {
        const int64_t c = static_cast<int64_t>((p[i] - origin_[i]) * inverse_);
        cell[i] = std::min<int64_t>(std::max<int64_t>(c, 0), shape_[i] - 1);
      }
      if (values_[(cell[0] * shape_[1] + cell[1]) * shape_[2] + cell[2]]) return true;
    }
    return false;
  }

 private:
  Mask values_;
  Eigen::Vector3d origin_;
  double inverse_;
  int64_t shape_[3];
};

BOOST_PYTHON_MODULE(_inside) {
  eigenpy::enableEigenPy();
  eigenpy::enableEigenPySpecific<Indices>();
  eigenpy::enableEigenPySpecific<Mask>();
  bp::class_<EnclosedSpace, boost::noncopyable>(
      "EnclosedSpace", "An object's interior grid, for the collider's test (inside.cpp).",
      bp::init<const Mask&, const Indices&, const Eigen::Vector3d&, double>(
          (bp::arg("values"), bp::arg("shape"), bp::arg("origin"), bp::arg("voxel"))))
      .def("holds", &EnclosedSpace::holds,
           (bp::arg("geometry_data"), bp::arg("shapes"), bp::arg("rot"), bp::arg("trans")),
           "Whether a shape's centre lies in the enclosed space (the hand at rot, trans).");
}
