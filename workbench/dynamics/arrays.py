"""CasADi functions evaluated from and into numpy arrays, with no DM in between.

Calling a ``casadi.Function`` from Python makes a DM of every argument and result, and
turning a result back into numpy (``np.array(dm)``) copies it element by element through a
Python list: on the collocated linearisation of src_paper (N = 100, four results of up to
9 x 900) that conversion takes 4.4 ms against 1.7 ms for the call itself, and the call
through :meth:`casadi.Function.buffer` 0.5 ms.  :class:`ArrayFunction` binds preallocated
numpy arrays to the function's buffer once and copies the caller's arrays in and the
results out; the values are the function's to the last bit.  The same holds for a
solver's arguments: a quadratic programme's constraint matrix of 250 x 400 takes 15-25 ms to
become a DM, the solve itself a few.
"""

from __future__ import annotations

import threading

import casadi as ca
import numpy as np


class ArrayFunction:
    """``f(*arrays)`` of a CasADi Function as a tuple of dense 2-D numpy arrays (each of the
    result's shape; a sparse result is scattered into zeros).

    Arguments of dense inputs: an array of the input's shape, or one of as many elements
    taken in the input's column-major order, as CasADi does; of a sparse input: its
    nonzeros, in CasADi's order.  :meth:`named` takes them by name, zeros for those not
    given; :meth:`stats` is the last evaluation's (a solver's status).  Thread-safe (one
    buffer, a lock).
    """

    def __init__(self, function: ca.Function):
        self.function = function
        self._buffer, self._evaluate = function.buffer()
        self._inputs = []
        for i in range(function.n_in()):
            sparsity = function.sparsity_in(i)
            self._inputs.append(np.zeros(sparsity.shape if sparsity.is_dense()
                                         else (sparsity.nnz(),), order="F"))
            self._buffer.set_arg(i, memoryview(self._inputs[-1].reshape(-1, order="F")))
        self._outputs, self._layouts = [], []
        for i in range(function.n_out()):
            sparsity = function.sparsity_out(i)
            values = np.zeros(sparsity.nnz())
            self._outputs.append(values)
            self._buffer.set_res(i, memoryview(values))
            self._layouts.append((sparsity.shape, None if sparsity.is_dense()
                                  else sparsity.get_triplet()))
        self._lock, self._stats = threading.Lock(), {}

    def __call__(self, *args) -> tuple:
        if len(args) != len(self._inputs):
            raise TypeError(f"{self.function.name()}: {len(self._inputs)} arguments, "
                            f"got {len(args)}")
        with self._lock:
            for buffer, value in zip(self._inputs, args):
                value = np.asarray(value, dtype=float)
                if value.shape == buffer.shape:
                    buffer[...] = value
                elif value.size != buffer.size:
                    raise ValueError(f"{self.function.name()}: an argument of {value.size} "
                                     f"elements for an input of {buffer.size}")
                else:                    # as many elements, in column-major order
                    buffer.reshape(-1, order="F")[...] = value.reshape(-1, order="F")
            self._evaluate()
            self._stats = self._buffer.stats()
            results = []
            for values, (shape, triplet) in zip(self._outputs, self._layouts):
                if triplet is None:
                    results.append(values.reshape(shape, order="F").copy())
                else:
                    dense = np.zeros(shape)
                    dense[triplet[0], triplet[1]] = values
                    results.append(dense)
        return tuple(results)

    def named(self, **values) -> dict:
        """The function of arguments given by input name (zeros for the others), its
        results by output name."""
        unknown = set(values) - set(self.function.name_in())
        if unknown:
            raise TypeError(f"{self.function.name()}: no input {sorted(unknown)[0]!r}")
        args = [values.get(name, np.zeros(buffer.shape)) for name, buffer
                in zip(self.function.name_in(), self._inputs)]
        return dict(zip(self.function.name_out(), self(*args)))

    def stats(self) -> dict:
        """The statistics of the last evaluation (a solver's ``success``, ``return_status``)."""
        return self._stats
