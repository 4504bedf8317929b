"""Every numba kernel is compiled without run-time reference counting (but the one that
allocates): a kernel added with a plain ``@njit`` would bring back the atomic
``NRT_incref``/``NRT_decref`` pairs that took 30-44% of a long rod's fast run."""

import importlib
import pkgutil

from numba.core.registry import CPUDispatcher

from rodfall import _kernels

#: Kernels that allocate arrays or take typed lists, so need numba's runtime: the cell
#: grid's sort, and the batch driver around the lanes (its counts come once a run
#: enters or leaves the lanes, not per step: ``lanes_step`` is compiled without them;
#: ``_drive`` takes one lane's arrays, not the typed lists, and needs none).
ALLOCATING = {"rodfall._kernels.neighbors.build_cell_grid",
              "rodfall._kernels.batch.run_lanes"}


def _kernels_by_name() -> dict[str, CPUDispatcher]:
    found = {}
    for info in pkgutil.iter_modules(_kernels.__path__):
        module = importlib.import_module(f"{_kernels.__name__}.{info.name}")
        for name, obj in vars(module).items():
            if isinstance(obj, CPUDispatcher) and obj.py_func.__module__ == module.__name__:
                found[f"{module.__name__}.{name}"] = obj
    return found


def test_kernels_compile_without_reference_counting() -> None:
    kernels = _kernels_by_name()
    assert len(kernels) > 30  # the kernels were found at all
    with_nrt = {name for name, k in kernels.items() if k.targetoptions.get("_nrt", True)}
    assert with_nrt == ALLOCATING


def test_the_allocating_kernel_works() -> None:
    import numpy as np

    from rodfall._kernels.neighbors import build_cell_grid

    xy = np.array([[0.5, 0.5], [3.5, 0.5], [0.5, 3.5], [0.6, 0.4]])
    cell_start, order, sorted_xy = build_cell_grid(xy, 4.0, 4)
    assert cell_start[-1] == 4
    assert list(order[cell_start[0]:cell_start[1]]) == [0, 3]  # cell (0, 0), by index
    np.testing.assert_array_equal(sorted_xy, xy[order])
