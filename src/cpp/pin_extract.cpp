// ski_pin's compiled kernel: the one unit that reads pin's Python objects
// through boost.python (see pin_model.hpp).

#include <boost/python.hpp>

#include <pinocchio/constraints.hpp>

#include "pin_model.hpp"

namespace {

template <class T>
const T &extract_pin(PyObject *obj, const char *what) {
  boost::python::extract<const T &> ex(obj);
  if (!ex.check())
    type_error(std::string("expected a ") + what + " (the pin wheel the kernel was built on)");
  return ex();
}

}  // namespace

const pin::Model &extract_model(PyObject *obj) {
  return extract_pin<pin::Model>(obj, "pinocchio.Model");
}

const pin::RigidConstraintModel &extract_constraint(PyObject *obj) {
  return extract_pin<pin::RigidConstraintModel>(obj, "pinocchio.RigidConstraintModel");
}
