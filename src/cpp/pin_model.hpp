// The Python pin.Model (and the constraint models) as C++ references. The
// extraction goes through boost.python, the pin wheel's own converter
// registry; it lives in pin_extract.cpp alone, so that no other unit parses
// boost.python's headers (about 0.5 GB and 2 s of the compiler per unit).
#pragma once

#include <pinocchio/algorithm/fwd.hpp>
#include <pinocchio/multibody.hpp>

#include "kernel.hpp"

namespace pin = pinocchio;

// The pinocchio.Model behind a Python object (TypeError when it is none).
const pin::Model &extract_model(PyObject *obj);
// The pinocchio.RigidConstraintModel behind a Python object.
const pin::RigidConstraintModel &extract_constraint(PyObject *obj);
