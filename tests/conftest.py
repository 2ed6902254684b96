import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

import pytest  # noqa: E402

from ski_pin.engine import backend, kernel, realtime  # noqa: E402


@pytest.fixture(params=["compiled", "numpy"])
def route(request):
    """Run the test on the compiled kernel and on the numpy reference.

    Physics tests use it so that the reference is checked against physics
    too, not only against the kernel (a bug in the numpy route once passed
    every physics test because they ran on the kernel alone).
    """
    if request.param == "numpy":
        with backend.numpy_route():
            forbid_the_kernel(request.getfixturevalue("monkeypatch"))
            yield "numpy"
    else:
        if not backend.available(warn=False):
            pytest.skip("the compiled kernel is not built")
        yield "compiled"


def forbid_the_kernel(monkeypatch) -> None:
    """Make any use of the compiled kernel fail the test.

    A chain's backend is chosen when its data is made, so a chain built
    before ``numpy_route()`` would still run compiled: a test meant for the
    numpy route that used one would pass on the kernel without saying so.
    """

    def forbidden(*args, **kwargs):
        raise AssertionError(
            "the compiled kernel ran in a numpy-route test: a chain made before "
            "numpy_route() keeps its backend (use problems.leg() inside the test, "
            "or mech.replace(backend='reference'))"
        )

    for module in (backend, kernel, realtime):
        monkeypatch.setattr(module, "compiled_module", forbidden)
