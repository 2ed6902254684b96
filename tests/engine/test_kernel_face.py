"""The kernel's typed face: a description struct, typed results, a stub, no GIL.

The compiled kernel takes one ``ChainSpec`` (no positional lists, no ids as
floats), returns a ``BatchResult`` with named arrays, ships ``_kernel.pyi``
(which mypy reads, and which matches the built module), and releases the
GIL through a batch call, so threads with their own data run at once.
"""

import importlib.util
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import problems
from ski_pin.engine import backend, kernel
from ski_pin.exceptions import InputError

ROOT = Path(__file__).resolve().parents[2]
STUB = ROOT / "src" / "ski_pin" / "engine" / "_kernel.pyi"
BUILT = backend.available(warn=False)
needs_kernel = pytest.mark.skipif(not BUILT, reason="the compiled kernel is not built")


@needs_kernel
def test_the_kernel_takes_a_typed_description_and_refuses_a_bad_one():
    module = backend.compiled_module()
    leg = problems.leg("left")
    spec = module.ChainSpec()
    with pytest.raises(TypeError):
        spec.end_effector_frame = "ski_plate_E"  # an id, not a name
    with pytest.raises(TypeError):
        spec.closures = [[1, 2, 6]]  # ClosureSpec objects, not number lists
    spec.closures = [
        module.ClosureSpec(c.parent_frame_id, c.child_frame_id, c.rows)
        for c in leg.closures
    ]
    spec.end_effector_frame = leg.frame_id(leg.end_effector_frame)
    spec.actuated_v = [int(i) for i in leg.actuated_v]
    spec.actuated_q = [int(i) for i in leg.actuated_q]
    spec.actuator_names = list(leg.actuator_names)[:-1]  # one name short
    spec.lower, spec.upper = leg.actuator_lower.copy(), leg.actuator_upper.copy()
    with pytest.raises(InputError, match="differ in number"):
        module.ChainKernel(leg.model, leg.model, spec)
    spec.actuator_names = list(leg.actuator_names)
    bad = module.ClosureSpec(10**6, 1, 6)
    spec.closures = [*spec.closures, bad]
    with pytest.raises(InputError, match="closure frame id out of range"):
        module.ChainKernel(leg.model, leg.model, spec)


@needs_kernel
def test_a_batch_returns_named_arrays_equal_to_the_dataclass_api():
    leg = problems.leg("left")
    traj = problems.paper_motion("left", 30)
    q = np.atleast_2d(leg.closed_configuration(traj.pose))
    out = backend.compiled_module().batch(
        kernel.chain_kernel(leg), q, traj.pose, traj.twist, traj.accel,
        np.zeros((0, 6)),
    )  # fmt: skip
    assert type(out).__name__ == "BatchResult"
    ref = leg.inverse_dynamics(traj)
    np.testing.assert_array_equal(out.u, ref.actuator_forces)
    np.testing.assert_array_equal(out.lam, ref.multipliers)
    assert out.deflection is None and out.member_forces is None  # not compliant


@needs_kernel
def test_the_stub_matches_the_built_module(tmp_path):
    run = subprocess.run(
        [sys.executable, "-m", "nanobind.stubgen", "-q", "-m",
         "ski_pin.engine._kernel", "-o", str(tmp_path / "_kernel.pyi")],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    fresh = (tmp_path / "_kernel.pyi").read_text()
    assert fresh == STUB.read_text(), (
        "src/ski_pin/engine/_kernel.pyi is stale: regenerate it with "
        "python -m nanobind.stubgen -m ski_pin.engine._kernel -o "
        "src/ski_pin/engine/_kernel.pyi"
    )


@pytest.mark.skipif(
    importlib.util.find_spec("mypy") is None, reason="mypy is a test dependency"
)
def test_mypy_passes_on_the_package_and_reads_the_stub(tmp_path):
    # The whole package, with the stub, type-checks; and the stub is read: a
    # wrong type handed to the kernel's struct is an error mypy reports.
    ok = subprocess.run(
        [sys.executable, "-m", "mypy", "--no-incremental"],
        cwd=ROOT, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert ok.returncode == 0, ok.stdout[-3000:]
    wrong = tmp_path / "wrong.py"
    wrong.write_text(
        "from ski_pin.engine import _kernel\n"
        "spec = _kernel.ChainSpec()\n"
        "spec.end_effector_frame = 'ski_plate_E'\n"
    )
    bad = subprocess.run(
        [sys.executable, "-m", "mypy", "--no-incremental", str(wrong)],
        cwd=ROOT, capture_output=True, text=True, timeout=600,
        env=dict(os.environ, MYPYPATH=str(ROOT / "src")),
    )  # fmt: skip
    assert bad.returncode == 1, bad.stdout
    wanted = 'Incompatible types in assignment (expression has type "str", variable'
    assert wanted in bad.stdout, bad.stdout


@needs_kernel
def test_a_batch_call_releases_the_gil_so_another_thread_runs_meanwhile():
    # While one thread is inside a batch call, this thread keeps running
    # Python. With the GIL held through the call no bytecode of this thread
    # could run until it returned: no clock reading of ours could fall inside
    # the middle half of any call. (On a loaded machine the OS may still keep
    # us off a core for a few calls, so most, not all, calls are asked for.)
    leg = problems.leg("left").replace()  # its own data: its own kernel
    traj = problems.paper_motion("left", 400)
    q = np.atleast_2d(leg.closed_configuration(traj.pose))
    module = backend.compiled_module()
    k = kernel.chain_kernel(leg)
    args = (k, q, traj.pose, traj.twist, traj.accel, np.zeros((0, 6)))
    module.batch(*args)  # warm
    calls: list[tuple[float, float]] = []

    def work():
        for _ in range(20):
            start = time.perf_counter()
            module.batch(*args)
            calls.append((start, time.perf_counter()))

    worker = threading.Thread(target=work)
    readings = []
    worker.start()
    while worker.is_alive():
        readings.append(time.perf_counter())
    worker.join()
    t = np.array(readings)
    seen = 0
    for start, end in calls:
        quarter = 0.25 * (end - start)
        seen += bool(np.any((t > start + quarter) & (t < end - quarter)))
    assert min(e - s for s, e in calls) > 1e-3  # each call long enough to see
    assert seen >= 15, f"this thread ran inside {seen} of the 20 calls"
