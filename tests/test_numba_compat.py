"""What spacectl takes from numba beyond its stable public API; each test names numba's version when it fails.

- :mod:`spacectl.model.numba_compat`: a compiled overload's entry point (``overloads[sig].entry_point``,
  an internal), called from Python without numba's per-call type dispatch;
- :mod:`spacectl.model.tree`: the experimental StructRef API (``numba.experimental.structref``) for the
  ModelRef and the Data: ``structref.new`` in compiled code, fields read from Python through the proxy,
  and arrays shared, not copied, between the Data and the numpy buffers Python reads the results from.
"""

from __future__ import annotations

import numba
import numpy as np

from spacectl.model import dynamics
from spacectl.model.entry import entry_for
from spacectl.model.numba_compat import resolved
from spacectl.model.tree import Data, make_workspace

NUMBA = f"numba {numba.__version__}"


def test_the_resolved_overload_skips_numbas_dispatch(paper_robot):
    """The internal is there (else Robot's calls from Python fall back to numba's slower dispatch) and the
    entry point gives the dispatcher's result."""
    data, arrays = make_workspace(paper_robot.model)
    q = np.linspace(0.1, 0.9, paper_robot.nq)
    entry = entry_for(dynamics.mass_matrix, result=False)
    entry(data, (q,))
    H = arrays["H"].copy()
    arrays["H"][:] = 0.0
    fast = resolved(entry, data, (q,))
    assert fast is not entry, (
        f"{NUMBA} no longer gives a compiled overload's entry_point: spacectl.model.numba_compat falls back "
        "to numba's per-call dispatch (right, but slower from Python); find the new way or accept the cost"
    )
    fast(data, (q,))
    np.testing.assert_array_equal(arrays["H"], H)


@numba.njit
def _fields(data):
    """What compiled code reads through the Data: its ModelRef's kind and masses, and its own H."""
    return data.model.kind, data.model.mass, data.H


def test_structref_proxies_share_their_arrays_with_python(paper_robot):
    """The Data and its ModelRef hold the arrays they were made with, not copies: compiled code reads the
    Model's own arrays through them, and a kernel's result is in the numpy buffer Python reads."""
    model = paper_robot.model
    data, arrays = make_workspace(model)
    message = f"{NUMBA}: the StructRef behaviour spacectl.model.tree relies on has changed"
    assert isinstance(data, Data), message
    kind, mass, H = _fields(data)
    assert kind == model.kind and np.shares_memory(mass, model.mass), message
    assert np.shares_memory(H, arrays["H"]), message
    q = np.linspace(0.1, 0.9, paper_robot.nq)
    entry_for(dynamics.mass_matrix, result=False)(data, (q,))
    np.testing.assert_array_equal(arrays["H"], paper_robot.mass_matrix(q), err_msg=message)
