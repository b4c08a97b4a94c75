"""Eq. 18's history sum from a state-space realization of the IRF (stepper.solve.realization,
stepper.solve.history): O(order x inputs) per step, O(modes x (inputs + outputs)) in decoupled
modes, no IRF in memory, runs of any length."""
import numpy as np

from stepper.runtime.compiled import kernel
from stepper.runtime.dense import matvec
from stepper.solve.realization import Realization


class RecursiveHistory:
    """The same sum from a realization H_j = C A^(j-1) B: with the state
    s_n = sum_{i<n} A^(n-1-i) B mu_i, history_{n+1} = C A s_n, and s_{n+1} = A s_n + B mu_n.
    A realization in decoupled modes (Realization.modal) is advanced through its diagonals."""

    def __init__(self, realization: Realization, capacity: int = 0):
        self.modal = realization.modal
        if self.modal is None:
            self.A, self.B = realization.A, realization.B
            self.CA = realization.C @ realization.A
        self.state = np.zeros(realization.order)

    def push(self, mu: np.ndarray) -> None:
        if self.modal is None:
            self.state = advance_state(self.A, self.B, self.state, mu)
        else:
            advance_modal_state(self.modal.transition, self.modal.gains, self.state, self.modal.input_shapes.T @ mu)

    def history(self) -> np.ndarray:
        if self.modal is None:
            return self.CA @ self.state
        m = self.modal
        out = np.empty(m.output_shapes.shape[0])
        modal_output_into(m.transition, m.gains, m.output_shapes, self.state, np.zeros(m.gains.shape[1]), out,
                          np.empty(m.gains.shape[1]))
        return out


@kernel
def advance_state(A, B, state, mu):
    return A @ state + B @ mu


@kernel
def advance_modal_state(transition, gains, state, p):
    """state = A state + B mu for a ModalForm, in place, from the input's modal share
    p = Phi_in^T mu: each mode's 2 x 2 step."""
    m = transition.shape[1]
    for j in range(m):
        eta, rate = state[j], state[m + j]
        state[j] = transition[0, j] * eta + transition[1, j] * rate + gains[0, j] * p[j]
        state[m + j] = transition[2, j] * eta + transition[3, j] * rate + gains[1, j] * p[j]


@kernel
def modal_output_into(transition, gains, output_shapes, state, p, out, work):
    """out = C (A state + B mu) for a ModalForm, given p = Phi_in^T mu: Phi_out times the modal
    displacements one step on (p = 0: the history C A state). ``work``: the modes' count of
    doubles."""
    m = transition.shape[1]
    eta = work[:m]
    for j in range(m):
        eta[j] = transition[0, j] * state[j] + transition[1, j] * state[m + j] + gains[0, j] * p[j]
    matvec(output_shapes, eta, out)
