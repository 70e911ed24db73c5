#include "bindings.hpp"
#include "kin_core/arm_model.hpp"

namespace kin_core::bindings {

void init_arm_model(py::module_& m) {
  py::class_<SegmentDescription>(m, "SegmentDescription", "One revolute segment (SI units).")
      .def(py::init<>())
      .def_readwrite("name", &SegmentDescription::name)
      .def_readwrite("axis", &SegmentDescription::axis)
      .def_readwrite("lower", &SegmentDescription::lower)
      .def_readwrite("upper", &SegmentDescription::upper)
      .def_readwrite("translation", &SegmentDescription::translation)
      .def_readwrite("radius", &SegmentDescription::radius);
  py::class_<ToolDescription>(m, "ToolDescription", "The fixed tool segment (SI units).")
      .def(py::init<>())
      .def_readwrite("name", &ToolDescription::name)
      .def_readwrite("translation", &ToolDescription::translation)
      .def_readwrite("radius", &ToolDescription::radius);
  py::class_<BoxDescription>(m, "BoxDescription", "An axis-aligned box (SI units).")
      .def(py::init<>())
      .def_readwrite("size", &BoxDescription::size)
      .def_readwrite("center", &BoxDescription::center);
  py::class_<ArmDescription>(m, "ArmDescription", "Everything an arm file says (SI units).")
      .def(py::init<>())
      .def_readwrite("name", &ArmDescription::name)
      .def_readwrite("segments", &ArmDescription::segments)
      .def_readwrite("tool", &ArmDescription::tool)
      .def_readwrite("servicer_body", &ArmDescription::servicer_body);

  py::class_<ArmModel, std::shared_ptr<ArmModel>>(m, "ArmModel",
                                                   "The arm's kinematic chain (immutable).")
      .def(py::init<ArmDescription>(), py::arg("description"),
           "Validates the description (InputError names the field) and builds the KDL chain.")
      .def_property_readonly("name", [](const ArmModel& a) { return a.description().name; })
      .def_property_readonly("dof", &ArmModel::dof, "Number of joints.")
      .def_property_readonly("lower", &ArmModel::lower, "Lower joint limits (dof,), radians.")
      .def_property_readonly("upper", &ArmModel::upper, "Upper joint limits (dof,), radians.")
      .def_property_readonly("reach", &ArmModel::reach, "Sum of link lengths, metres.")
      .def_property_readonly("description", &ArmModel::description)
      .def(
          "forward", [](const ArmModel& a, const Eigen::VectorXd& q) { return a.forward(q).matrix(); },
          py::arg("q"), "Gripper frame (4, 4) in the base frame for joints q (dof,), radians.")
      .def("within_limits", &ArmModel::within_limits, py::arg("q"), py::arg("tolerance") = 1e-9,
           "True when every joint of q (dof,) lies within its limits.")
      .def(
          "capsules",
          [](const ArmModel& a, const Eigen::VectorXd& q) {
            py::list out;
            for (const LinkCapsule& c : a.capsules(q)) out.append(py::make_tuple(c.a, c.b, c.radius));
            return out;
          },
          py::arg("q"), "Link capsules [(a (3,), b (3,), radius)] in the base frame, metres.");
}

}  // namespace kin_core::bindings
