"""NaN-aware column statistics shared by the analysis modules (no warnings on empty data)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


def mean_se(
    values: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64]]:
    """Mean, standard error ``std(ddof=1)/sqrt(n)`` and count ``n`` over axis 0.

    Non-finite entries are left out; the mean is NaN where ``n = 0``, the standard error
    where ``n < 2``.
    """
    finite = np.isfinite(values)
    n = finite.sum(axis=0)
    mean = np.full(n.shape, np.nan)
    np.divide(np.where(finite, values, 0.0).sum(axis=0), n, out=mean, where=n > 0)
    dev2 = np.where(finite, (values - mean) ** 2, 0.0).sum(axis=0)
    var = np.full(n.shape, np.nan)
    np.divide(dev2, (n - 1) * n, out=var, where=n > 1)
    return mean, np.sqrt(var), n.astype(np.int64)
