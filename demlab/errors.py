"""Errors that speak: every message names the field, the grain and the fix."""


class DemlabError(Exception):
    """Base class of every error demlab raises on purpose."""


class SceneError(DemlabError, ValueError):
    """Bad input: a scene, a packing request or a parameter that cannot be used."""


class StabilityError(DemlabError, RuntimeError):
    """A time step above the critical estimate, or a run that blew up."""


class FaultError(DemlabError, RuntimeError):
    """A fault found during a run: tunnelling, a grain far outside the domain, ..."""
