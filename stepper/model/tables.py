"""A Problem as flat tables, the form the compiled step loop (stepper.solve.step_kernel) reads.

One row per body in an integer table ``BI`` and a float table ``BF``; the body's arrays
(inertia, matrices, shapes, load tables, history buffers) lie one after another in a flat
float buffer ``F`` at the offsets the ``O_*`` columns of ``BI`` give. Joints are rows of
``JI``/``JF`` over a table of body points (``PI``/``PF``, their displacement maps in ``JN``).
The columns are named here once; nothing else knows the layout's numbers.
"""
import numpy as np

# body kinds
FRAME_BODY, LINEAR_FE, POINT_MASS = 0, 1, 2

# BI columns: what the body is
KIND, START, SIZE, BORDER, FRAME, FLOATING, CONVOLUTION, HISTORY, FORCES, BALANCED, ORDER, NEAR, COUNT, \
    CAPACITY, SEGMENTED, HAS_DAMPING, G_INVERTIBLE, CASES, ACTIVE, ATTACHMENTS, STIFFENING = range(21)
# BI columns: offsets into F
O_I0, O_S1, O_I03, O_I04, O_S2, O_S3, O_M, O_K, O_C, O_G, O_GINV, O_NEAR, O_ACC, O_MU, O_A, O_B, O_CA, \
    O_STATE, O_POINTS, O_SHAPES, O_BODY_FRAME, O_FORCE_TABLE, O_TORQUE_TABLE, O_LAM, O_KNOWN, O_INVERSE, \
    O_MOMENTUM, O_RATE, O_INPUT_SHAPES, O_MODAL_LOAD, O_GEOMETRIC, O_ACTIVE, O_COEFFICIENTS, O_RATES, O_WEIGHTS, \
    O_WEIGHT_RATES, O_ATTACHED, O_FORCE_ATTACHMENT, O_PRODUCTS, O_ATTACHMENT_POINTS, O_CASE_WORK = range(21, 62)
BI_COLUMNS = 62
# BF columns
MASS, I02, THETA0, CENTRIFUGAL, CORIOLIS, GX, GY, R0X, R0Y = range(9)
BF_COLUMNS = 9

# geometric stiffening by load cases (stepper.model.load_cases): CASES coefficients c (canonical order,
# at O_COEFFICIENTS; their frame derivatives, CASES x 3, at O_RATES) of a body whose file has
# load cases and whose every force and joint point is an attachment point (ATTACHMENTS of them,
# body frame, ATTACHMENTS x 2, at O_ATTACHMENT_POINTS; the forces on them, ATTACHMENTS x 2, at
# O_ATTACHED; each applied force's point at O_FORCE_ATTACHMENT; room for the applied forces,
# FORCES x 2, at O_CASE_WORK); with the effect (STIFFENING)
# the ACTIVE cases whose K_G is not zero, their indices at O_ACTIVE, their matrices stacked
# (ACTIVE n x n) at O_GEOMETRIC, their c and rates at O_WEIGHTS and O_WEIGHT_RATES, and room for
# the products K_G,i q at O_PRODUCTS

# history kinds of a convolution body; a state space's arrays at O_A, O_B, O_CA: A, B, C A (dense)
# or, in decoupled modes (stepper.solve.realization.ModalForm), transition, gains, Phi_out (and Phi_in
# at O_INPUT_SHAPES, Phi_in^T lambda_n at O_MODAL_LOAD)
FIR, STATE_SPACE, MODAL_STATE_SPACE = 0, 1, 2

# joint kinds and JI / JF columns
REVOLUTE, POINT_ON_LINE, ANGLE_DRIVER, WELD = range(4)
J_KIND, J_ROW, J_A, J_B, J_THETA_A, J_THETA_B = range(6)  # J_B = -1: the ground
J_X, J_Y, J_NX, J_NY, J_ANGLE = range(5)  # ground point or line origin (m), line normal, weld angle (rad)
# PI columns of a body point: its body, the offset of its displacement map (2 x columns) in JN, its
# columns, its attachment point on the body (-1: none; stepper.model.load_cases)
P_BODY, P_SHAPE, P_COLUMNS, P_ATTACHMENT = range(4)


def body_rows(bodies, starts):
    """The static part of BI and BF: what each body is and where its coordinates start."""
    BI = np.zeros((len(bodies), BI_COLUMNS), dtype=np.int64)
    BF = np.zeros((len(bodies), BF_COLUMNS))
    for i, (body, start) in enumerate(zip(bodies, starts)):
        BI[i, KIND], BI[i, START], BI[i, SIZE] = body.table_kind, start, body.n
        BI[i, FRAME], BI[i, BORDER] = body.n_frame, body.n_border
        BI[i, FLOATING] = getattr(body, "floating", False)
        BF[i, THETA0] = getattr(body, "theta0", 0.0)
        BF[i, R0X], BF[i, R0Y] = getattr(body, "R0", (0.0, 0.0))
    return BI, BF


class Buffer:
    """Arrays laid end to end in one float buffer; ``add`` returns an array's offset."""

    def __init__(self):
        self.parts, self.size = [], 0

    def add(self, array) -> int:
        a = np.ascontiguousarray(array, dtype=float).ravel()
        self.parts.append(a)
        self.size += a.size
        return self.size - a.size

    def array(self) -> np.ndarray:
        return np.concatenate(self.parts) if self.parts else np.zeros(0)
