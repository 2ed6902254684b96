// The Python pin.Model (and other pin objects) as C++ references, through
// boost.python: the kernel links the pin wheel's own boost.python, whose
// converter registry the pin module filled.
#pragma once

#include <boost/python.hpp>

#include <pinocchio/multibody.hpp>

#include "kernel.hpp"

namespace pin = pinocchio;

template <class T>
const T &extract_pin(PyObject *obj, const char *what) {
  boost::python::extract<const T &> ex(obj);
  if (!ex.check())
    type_error(std::string("expected a ") + what + " (the pin wheel the kernel was built on)");
  return ex();
}

inline const pin::Model &extract_model(PyObject *obj) {
  return extract_pin<pin::Model>(obj, "pinocchio.Model");
}
