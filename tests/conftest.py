import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

import pytest  # noqa: E402

from ski_pin.engine import kernel  # noqa: E402


@pytest.fixture(params=["compiled", "numpy"])
def route(request):
    """Run the test on the compiled kernel and on the numpy reference.

    Physics tests use it so that the reference is checked against physics
    too, not only against the kernel (a bug in the numpy route once passed
    every physics test because they ran on the kernel alone).
    """
    if request.param == "numpy":
        with kernel.numpy_route():
            yield "numpy"
    else:
        if not kernel.available():
            pytest.skip("the compiled kernel is not built")
        yield "compiled"
