// The contact search's per-candidate loop, compiled (contacts.py; paper 3.5, Algorithm 2).
//
// For one finger in one grasp frame, its pool of candidates (candidates.py) is ordered,
// best-aligned first (the force-axis cosine at the reach-map seed, less the inverted
// normal's component along a push to oppose; in the sphere model ties go to the bigger
// sphere), and at most max_candidates are tried in that order until one passes: the
// finger set to one damped least-squares step from the candidate's reach-map seed
// (within the joint limits; mimic joints following), the tip
// pose, the iterative IK where the step missed its target, the tip model's cap (or, for a
// finger with fewer than three joints, whose tip centre cannot be put on a target in
// general, the tangent touch of its tip sphere at the reachable centre nearest the
// target), the collision test of the finger and the exact force-direction filter. And a
// finger without contact: the first of its free postures that hits nothing. The same pinocchio functions as
// the Python API (forward kinematics, frame Jacobian, geometry placements, coal collision
// pairs) run on the Python objects themselves: the Model and GeometryModel of HandModel and
// HandCollider, the GeometryData of the collider's query (its active pairs). Poses in the
// hand root frame, metres; joint values in radians.
// The placer's constructor takes 26 arguments (boost.python's default limit: 15).
#define BOOST_PYTHON_MAX_ARITY 27

#include <pinocchio/multibody.hpp>
#include <pinocchio/geometry.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/geometry.hpp>
#include <pinocchio/collision/collision.hpp>

#include <boost/python.hpp>
#include <eigenpy/eigenpy.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <vector>

namespace bp = boost::python;
namespace pin = pinocchio;

using Rows3 = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
using Indices = Eigen::Matrix<int64_t, Eigen::Dynamic, 1>;

namespace {

struct Mimic {
  Eigen::Index dst, src;
  double mul, off;
};

std::vector<Eigen::Index> indices(const Eigen::VectorXd& values, const char* what) {
  std::vector<Eigen::Index> out;
  for (Eigen::Index i = 0; i < values.size(); ++i) {
    if (values[i] < 0 || values[i] != std::floor(values[i])) {
      throw std::invalid_argument(std::string("FingerPlacer: ") + what +
                                  " must hold non-negative integers");
    }
    out.push_back(static_cast<Eigen::Index>(values[i]));
  }
  return out;
}

}  // namespace

// One finger of one hand: its joints, tip model and filters (HandModel, Finger, TipModel).
class FingerPlacer {
 public:
  FingerPlacer(bp::object model, bp::object geometry, const Eigen::VectorXd& cols,
               const Eigen::MatrixXd& mimics, int tip_frame, const Eigen::MatrixXd& select,
               const Eigen::VectorXd& flex, const Eigen::VectorXd& closing,
               const Eigen::VectorXd& lower, const Eigen::VectorXd& upper, double tip_radius,
               bool whole_cap, const Eigen::Vector3d& cap_axis, double cos_cap,
               double force_cos, double tolerance, int iterations, double stall,
               double damping, double touch_cos, const Eigen::MatrixXd& seed_values,
               const Rows3& seed_points, const Eigen::MatrixXd& seed_steps,
               const Rows3& normals, int max_candidates, const Eigen::MatrixXd& free_postures)
      : model_obj_(model),
        geometry_obj_(geometry),
        model_(bp::extract<const pin::Model&>(model)),
        geometry_(bp::extract<const pin::GeometryModel&>(geometry)),
        data_(model_),
        cols_(indices(cols, "cols")),
        flex_(indices(flex, "flex")),
        tip_frame_(tip_frame),
        select_(select),
        closing_(closing),
        lower_(lower),
        upper_(upper),
        radius_(tip_radius),
        whole_cap_(whole_cap),
        cap_axis_(cap_axis),
        cos_cap_(cos_cap),
        force_cos_(force_cos),
        tol2_(tolerance * tolerance),
        tolerance_(tolerance),
        iterations_(iterations),
        stall_(stall),
        damping_(damping),
        touch_cos_(touch_cos),
        seed_values_(seed_values),
        seed_points_(seed_points),
        seed_steps_(seed_steps),
        normals_(normals),
        max_candidates_(max_candidates),
        free_postures_(free_postures),
        jacobian_(6, model_.nv) {
    const Eigen::Index k = static_cast<Eigen::Index>(cols_.size());
    if (select.rows() != model_.nv || select.cols() != k || lower.size() != k ||
        upper.size() != k || closing.size() != k || mimics.cols() != 4 ||
        tip_frame < 0 || tip_frame >= static_cast<int>(model_.nframes)) {
      throw std::invalid_argument("FingerPlacer: the finger's arrays do not fit the model");
    }
    if (seed_values.cols() != k || seed_steps.cols() != 3 * k ||
        seed_points.rows() != seed_values.rows() || seed_steps.rows() != seed_values.rows() ||
        max_candidates < 0 || free_postures.cols() != k) {
      throw std::invalid_argument("FingerPlacer: the reach map's arrays do not fit the finger");
    }
    for (Eigen::Index c : cols_) {
      if (c >= model_.nq) throw std::invalid_argument("FingerPlacer: a column is out of q");
    }
    for (Eigen::Index f : flex_) {
      if (f >= k) throw std::invalid_argument("FingerPlacer: a flexion index is out of range");
    }
    for (Eigen::Index r = 0; r < mimics.rows(); ++r) {
      Eigen::Index dst = static_cast<Eigen::Index>(mimics(r, 0));
      Eigen::Index src = static_cast<Eigen::Index>(mimics(r, 1));
      if (dst < 0 || src < 0 || dst >= model_.nq || src >= model_.nq) {
        throw std::invalid_argument("FingerPlacer: a mimic joint is out of q");
      }
      mimics_.push_back({dst, src, mimics(r, 2), mimics(r, 3)});
    }
  }

  // The pool's order (indices into it): score descending, ties to the lower sphere index
  // (the bigger sphere), then to the earlier entry (as numpy's stable argsort and lexsort
  // order). push: None or (3,); sphere: None (the reach model) or the pool's spheres.
  Indices order(const Eigen::VectorXd& cos, const Rows3& inverted, bp::object push,
                bp::object sphere) const {
    const Eigen::Index n = cos.size();
    if (inverted.rows() != n) {
      throw std::invalid_argument("FingerPlacer.order: cos and inverted disagree");
    }
    Eigen::VectorXd score = cos;
    if (!push.is_none()) {
      const Eigen::Vector3d p = bp::extract<Eigen::Vector3d>(push);
      for (Eigen::Index i = 0; i < n; ++i) score[i] -= inverted.row(i).dot(p);
    }
    Indices spheres = Indices::Zero(n);
    if (!sphere.is_none()) {
      spheres = bp::extract<Indices>(sphere);
      if (spheres.size() != n) {
        throw std::invalid_argument("FingerPlacer.order: the spheres disagree with cos");
      }
    }
    std::vector<Eigen::Index> idx(n);
    std::iota(idx.begin(), idx.end(), 0);
    std::stable_sort(idx.begin(), idx.end(), [&](Eigen::Index a, Eigen::Index b) {
      return -score[a] < -score[b] || (score[a] == score[b] && spheres[a] < spheres[b]);
    });
    Indices out(n);
    for (Eigen::Index i = 0; i < n; ++i) out[i] = idx[i];
    return out;
  }

  // The first candidate of a pool that passes, as (its sample, joint vector); (-1, None)
  // when none does. q: the hand's joint vector with the fingers placed so far;
  // geometry_data: the collider's query for this finger (the object already placed for
  // the frame); the pool (Pool): surface samples, target tip centres, reach-map seeds,
  // inverted normals (root frame), seed cosines, spheres (None in the reach model); push:
  // the direction to oppose (None: none); rot: the palm rotation (object frame).
  bp::tuple first(const Eigen::VectorXd& q, bp::object geometry_data, const Indices& samples,
                  const Rows3& targets, const Indices& seeds, const Rows3& inverted,
                  const Eigen::VectorXd& cos, bp::object push, bp::object sphere,
                  const Eigen::Matrix3d& rot) {
    const Eigen::Index n = samples.size();
    if (q.size() != model_.nq || targets.rows() != n || seeds.size() != n ||
        inverted.rows() != n || cos.size() != n) {
      throw std::invalid_argument("FingerPlacer.first: the pool's arrays disagree");
    }
    for (Eigen::Index i = 0; i < n; ++i) {
      if (seeds[i] < 0 || seeds[i] >= seed_values_.rows() || samples[i] < 0 ||
          samples[i] >= normals_.rows()) {
        throw std::invalid_argument("FingerPlacer.first: a seed or sample is out of range");
      }
    }
    pin::GeometryData& gdata = bp::extract<pin::GeometryData&>(geometry_data);
    const Indices ranked = order(cos, inverted, push, sphere);
    const Eigen::Index tried = std::min<Eigen::Index>(n, max_candidates_);
    for (Eigen::Index r = 0; r < tried; ++r) {
      const Eigen::Index i = ranked[r];
      const Eigen::Vector3d target = targets.row(i).transpose();
      const Eigen::Vector3d inward = inverted.row(i).transpose();
      Eigen::VectorXd values = step(seeds[i], target);
      Eigen::VectorXd trial = with_finger(q, values);
      pin::SE3 tip = tip_pose(trial);
      const Eigen::Vector3d miss = tip.translation() - target;
      bool placed;
      if (low_dof()) {
        if (miss.dot(miss) >= tol2_) {  // the nearest reachable centre instead
          ik(q, target, values, true);
          trial = with_finger(q, values);
          tip = tip_pose(trial);
        }
        placed = touching(tip, target, inward);
      } else {
        if (miss.dot(miss) >= tol2_) {
          if (!ik(q, target, values, false)) continue;
          trial = with_finger(q, values);
          tip = tip_pose(trial);
        }
        placed = in_cap(tip.rotation().transpose() * inward);
      }
      // The collision test first: it rejects more candidates than the filter does.
      if (!placed || collides(trial, gdata)) continue;
      const Eigen::Vector3d axis = rot * force_axis(trial);
      if (-axis.dot(normals_.row(samples[i]).transpose()) >= force_cos_) {
        return bp::make_tuple(samples[i], trial);
      }
    }
    return bp::make_tuple(-1, bp::object());
  }

  // The first of the finger's free postures (HandModel.free_postures) at which it hits
  // nothing (geometry_data: the collider's query, the object placed), as q with the
  // finger in it; None when each hits something.
  bp::object free(const Eigen::VectorXd& q, bp::object geometry_data) {
    if (q.size() != model_.nq) {
      throw std::invalid_argument("FingerPlacer.free: q does not fit the model");
    }
    pin::GeometryData& gdata = bp::extract<pin::GeometryData&>(geometry_data);
    for (Eigen::Index r = 0; r < free_postures_.rows(); ++r) {
      const Eigen::VectorXd trial = with_finger(q, free_postures_.row(r).transpose());
      if (!collides(trial, gdata)) return bp::object(trial);
    }
    return bp::object();
  }

 private:
  bool low_dof() const { return cols_.size() < 3; }

  // FingerBatch.step_matrices' step from reach-map sample seed towards target, clipped.
  Eigen::VectorXd step(Eigen::Index seed, const Eigen::Vector3d& target) const {
    const Eigen::Index k = static_cast<Eigen::Index>(cols_.size());
    const Eigen::Vector3d d = target - seed_points_.row(seed).transpose();
    Eigen::VectorXd values(k);
    for (Eigen::Index j = 0; j < k; ++j) {
      const double moved = seed_steps_(seed, 3 * j) * d[0] +
                           seed_steps_(seed, 3 * j + 1) * d[1] +
                           seed_steps_(seed, 3 * j + 2) * d[2];
      values[j] = std::min(std::max(seed_values_(seed, j) + moved, lower_[j]), upper_[j]);
    }
    return values;
  }

  // q with the finger's actuated joints set to values, mimic joints following.
  Eigen::VectorXd with_finger(const Eigen::VectorXd& q, const Eigen::VectorXd& values) const {
    Eigen::VectorXd out = q;
    set_finger(out, values);
    return out;
  }

  void set_finger(Eigen::VectorXd& full, const Eigen::VectorXd& values) const {
    for (size_t j = 0; j < cols_.size(); ++j) full[cols_[j]] = values[j];
    for (const Mimic& m : mimics_) full[m.dst] = m.mul * full[m.src] + m.off;
  }

  pin::SE3 tip_pose(const Eigen::VectorXd& q) {
    pin::forwardKinematics(model_, data_, q);
    return pin::updateFramePlacement(model_, data_, tip_frame_);
  }

  // Tip-centre Jacobian (3 x k, root frame) w.r.t. the finger's actuated joints at q.
  Eigen::MatrixXd tip_jacobian(const Eigen::VectorXd& q) {
    jacobian_.setZero();
    pin::computeFrameJacobian(model_, data_, q, tip_frame_, pin::LOCAL_WORLD_ALIGNED,
                              jacobian_);
    return jacobian_.topRows<3>() * select_;
  }

  // HandModel.finger_ik: damped least squares from values (changed in place) within the
  // joint limits; false where the residual stays above the tolerance or stalls (closest:
  // true, values where it stopped).
  bool ik(const Eigen::VectorXd& q, const Eigen::Vector3d& target, Eigen::VectorXd& values,
          bool closest) {
    Eigen::VectorXd full = q;
    double last = std::numeric_limits<double>::infinity();
    for (int it = 0; it < iterations_; ++it) {
      set_finger(full, values);
      const Eigen::MatrixXd jac = tip_jacobian(full);
      const Eigen::Vector3d err = target - data_.oMf[tip_frame_].translation();
      const double size = err.dot(err);
      if (size < tol2_) return true;
      if (size > stall_ * last) return closest;
      last = size;
      const Eigen::Vector3d solved = solve3(jac * jac.transpose(), err);
      const Eigen::VectorXd step = jac.transpose() * solved;
      values = (values + step).cwiseMax(lower_).cwiseMin(upper_);
    }
    set_finger(full, values);
    const Eigen::Vector3d err = target - tip_pose(full).translation();
    return closest || err.dot(err) < tol2_;
  }

  // (gram + damping I) x = rhs by Cramer's rule (model.py's _solve3, the same steps).
  Eigen::Vector3d solve3(const Eigen::Matrix3d& gram, const Eigen::Vector3d& rhs) const {
    const double a = gram(0, 0) + damping_, b = gram(0, 1), c = gram(0, 2);
    const double d = gram(1, 0), e = gram(1, 1) + damping_, f = gram(1, 2);
    const double g = gram(2, 0), h = gram(2, 1), i = gram(2, 2) + damping_;
    const double x = rhs[0], y = rhs[1], z = rhs[2];
    const double c1 = e * i - f * h, c2 = f * g - d * i, c3 = d * h - e * g;
    const double det = a * c1 + b * c2 + c * c3;
    return Eigen::Vector3d((x * c1 + y * (c * h - b * i) + z * (b * f - c * e)) / det,
                           (x * c2 + y * (a * i - c * g) + z * (c * d - a * f)) / det,
                           (x * c3 + y * (b * g - a * h) + z * (a * e - b * d)) / det);
  }

  // TipModel.contact_ok: a unit direction (tip link frame, centre to contact) in the cap.
  bool in_cap(const Eigen::Vector3d& direction) const {
    return whole_cap_ || direction.dot(cap_axis_) >= cos_cap_;
  }

  // ContactSearch's tangent touch (fingers with < 3 joints): the sample on the tip sphere
  // within the IK tolerance, the sphere's normal there within the touch angle of the
  // surface's (inward: the inverted normal), on the cap.
  bool touching(const pin::SE3& tip, const Eigen::Vector3d& target,
                const Eigen::Vector3d& inward) const {
    const Eigen::Vector3d towards = target + radius_ * inward - tip.translation();
    const double dist = std::sqrt(towards.dot(towards));
    if (std::abs(dist - radius_) >= tolerance_ || towards.dot(inward) < touch_cos_ * dist) {
      return false;
    }
    return in_cap(tip.rotation().transpose() * (towards / dist));
  }

  bool collides(const Eigen::VectorXd& q, pin::GeometryData& gdata) {
    pin::updateGeometryPlacements(model_, data_, geometry_, gdata, q);
    return pin::computeCollisions(geometry_, gdata, true);
  }

  // filters.force_axis: u_1 of the flexion joints' tip Jacobian, along the closing motion.
  Eigen::Vector3d force_axis(const Eigen::VectorXd& q) {
    const Eigen::MatrixXd full = tip_jacobian(q);
    Eigen::MatrixXd jac(3, flex_.size());
    Eigen::VectorXd closing(flex_.size());
    for (size_t j = 0; j < flex_.size(); ++j) {
      jac.col(j) = full.col(flex_[j]);
      closing[j] = closing_[flex_[j]];
    }
    Eigen::Vector3d u;
    if (jac.cols() > 2) {
      Eigen::JacobiSVD<Eigen::MatrixXd> svd(jac, Eigen::ComputeThinU);
      u = svd.matrixU().col(0);
    } else if (jac.cols() == 2) {
      const double a = jac.col(0).dot(jac.col(0)), b = jac.col(0).dot(jac.col(1));
      const double c = jac.col(1).dot(jac.col(1));
      const double top = 0.5 * (a + c) + std::hypot(0.5 * (a - c), b);
      const Eigen::Vector2d v = a >= c ? Eigen::Vector2d(top - c, b)
                                       : Eigen::Vector2d(b, top - a);
      u = (v[0] != 0.0 || v[1] != 0.0) ? Eigen::Vector3d(jac * v)
                                         : Eigen::Vector3d(jac.col(0));
    } else {
      u = jac.col(0);
    }
    const double norm = std::sqrt(u.dot(u));
    if (norm > 0.0) u /= norm;
    return u.dot(jac * closing) < 0 ? Eigen::Vector3d(-u) : u;
  }

  bp::object model_obj_, geometry_obj_;  // keep the Python objects alive
  const pin::Model& model_;
  const pin::GeometryModel& geometry_;
  pin::Data data_;
  std::vector<Eigen::Index> cols_, flex_;
  std::vector<Mimic> mimics_;
  int tip_frame_;
  Eigen::MatrixXd select_;
  Eigen::VectorXd closing_, lower_, upper_;
  double radius_;
  bool whole_cap_;
  Eigen::Vector3d cap_axis_;
  double cos_cap_, force_cos_, tol2_, tolerance_;
  int iterations_;
  double stall_, damping_, touch_cos_;
  Eigen::MatrixXd seed_values_;
  Rows3 seed_points_;
  Eigen::MatrixXd seed_steps_;
  Rows3 normals_;
  Eigen::Index max_candidates_;
  Eigen::MatrixXd free_postures_;
  pin::Data::Matrix6x jacobian_;
};

BOOST_PYTHON_MODULE(_placer) {
  eigenpy::enableEigenPy();
  eigenpy::enableEigenPySpecific<Rows3>();
  eigenpy::enableEigenPySpecific<Indices>();
  bp::class_<FingerPlacer, boost::noncopyable>(
      "FingerPlacer", "One finger's candidate loop of the contact search (placer.cpp).",
      bp::init<bp::object, bp::object, const Eigen::VectorXd&, const Eigen::MatrixXd&, int,
               const Eigen::MatrixXd&, const Eigen::VectorXd&, const Eigen::VectorXd&,
               const Eigen::VectorXd&, const Eigen::VectorXd&, double, bool,
               const Eigen::Vector3d&, double, double, double, int, double, double,
               double, const Eigen::MatrixXd&, const Rows3&, const Eigen::MatrixXd&,
               const Rows3&, int, const Eigen::MatrixXd&>(
          (bp::arg("model"), bp::arg("geometry"), bp::arg("cols"), bp::arg("mimics"),
           bp::arg("tip_frame"), bp::arg("select"), bp::arg("flex"), bp::arg("closing"),
           bp::arg("lower"), bp::arg("upper"), bp::arg("tip_radius"), bp::arg("whole_cap"),
           bp::arg("cap_axis"), bp::arg("cos_cap"), bp::arg("force_cos"),
           bp::arg("tolerance"), bp::arg("iterations"), bp::arg("stall"),
           bp::arg("damping"), bp::arg("touch_cos"), bp::arg("seed_values"),
           bp::arg("seed_points"), bp::arg("seed_steps"), bp::arg("normals"),
           bp::arg("max_candidates"), bp::arg("free_postures"))))
      .def("order", &FingerPlacer::order,
           (bp::arg("cos"), bp::arg("inverted"), bp::arg("push"), bp::arg("sphere")),
           "The order a pool's candidates are tried in (indices into the pool).")
      .def("free", &FingerPlacer::free, (bp::arg("q"), bp::arg("geometry_data")),
           "q with the finger in its first free posture that hits nothing, or None.")
      .def("first", &FingerPlacer::first,
           (bp::arg("q"), bp::arg("geometry_data"), bp::arg("samples"), bp::arg("targets"),
            bp::arg("seeds"), bp::arg("inverted"), bp::arg("cos"), bp::arg("push"),
            bp::arg("sphere"), bp::arg("rot")),
           "The pool's first candidate that passes: (sample, joint vector), or (-1, None).");
}
