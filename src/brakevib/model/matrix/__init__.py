"""N-DOF friction-contact models from matrices: a model file (:mod:`.file`, TOML with
mass, damping and stiffness matrices, a load vector and friction contacts), its packed
parameter vector (:mod:`.layout`), the compiled equations (:mod:`.kernels`) and its
:class:`~brakevib.model.system.System` (:mod:`.system`)."""

from .file import MatrixContact, MatrixModel, read_model
from .system import load_model, model_system

__all__ = ["MatrixContact", "MatrixModel", "load_model", "model_system", "read_model"]
