"""Every warning and error class of romkit, in one module.

They are re-exported where users meet them: :class:`romkit.ThetaBoundWarning`,
:class:`romkit.IllConditionedWarning`, :class:`romkit.ModelVersionWarning`,
:class:`romkit.dynamics.IdentifiabilityWarning` and
:class:`romkit.stability.EDSDCheckpointError`. Filter warnings by these
classes and catch errors by type, never by message text::

    import warnings
    from romkit.exceptions import ThetaBoundWarning

    warnings.simplefilter("ignore", ThetaBoundWarning)

Bad arguments raise the built-in ``ValueError`` / ``TypeError`` with a message
naming the argument, the rule and the value (see :mod:`romkit.utils`).
"""

__all__ = [
    "DivergenceWarning",
    "EDSDCheckpointError",
    "IdentifiabilityWarning",
    "IllConditionedWarning",
    "ModelVersionWarning",
    "OrderWarning",
    "SimulationDivergedError",
    "ThetaBoundWarning",
    "ThetaMixtureWarning",
]


class IllConditionedWarning(RuntimeWarning):
    """The correlation matrix was ill-conditioned (nugget raised, or variance unreliable)."""


class ThetaBoundWarning(UserWarning):
    """A fitted correlation parameter ended on a bound of ``theta_bounds``."""


class ThetaMixtureWarning(UserWarning):
    """The importance weights of Kriging's theta mixture collapsed onto a few draws."""


class IdentifiabilityWarning(UserWarning):
    """The data do not determine every kernel coefficient of a per-bin system."""


class EDSDCheckpointError(ValueError):
    """An EDSD checkpoint cannot be resumed: unreadable, edited, or written for another run."""


class ModelVersionWarning(UserWarning):
    """A saved model was written by other versions of romkit or its dependencies."""


class SimulationDivergedError(RuntimeError):
    """A free-run simulation left the range in which the model is meaningful."""


class DivergenceWarning(RuntimeWarning):
    """A fitted model's free run diverged on (some of) its own training records."""


class OrderWarning(UserWarning):
    """A higher model order does not predict held-out training data better."""
