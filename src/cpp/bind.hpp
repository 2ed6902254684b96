// ski_pin's compiled kernel: the nanobind types its binding units share.
#pragma once

#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <initializer_list>

#include "kernel.hpp"

namespace nb = nanobind;

using Arr1 = nb::ndarray<double, nb::numpy, nb::ndim<1>, nb::c_contig>;
using Arr2 = nb::ndarray<double, nb::numpy, nb::ndim<2>, nb::c_contig>;
using In1 = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using In2 = nb::ndarray<const double, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
using In = nb::ndarray<const double, nb::c_contig, nb::device::cpu>;

// ski_pin.exceptions.SimulationDivergedError (module.cpp).
extern nb::handle g_diverged_error;

// A float64 numpy array of ``shape`` that owns its buffer (module.cpp):
// zeroed, or left for the caller to fill whole (``filled``).
nb::ndarray<double, nb::numpy> new_array(std::initializer_list<size_t> shape, bool filled = false);

// The forward simulation's class, bound into the module (sim.cpp).
void bind_simulator(nb::module_ &m);
