"""register(id, entry_point, **kwargs), make(id, **kwargs), registry {id: EnvSpec}, spec(id)."""
import importlib
from dataclasses import dataclass, field

from gymnasium import error

registry = {}


@dataclass
class EnvSpec:
    id: str
    entry_point: str
    kwargs: dict = field(default_factory=dict)
    nondeterministic: bool = False
    max_episode_steps: int = None

    def make(self, **kwargs):
        return make(self, **kwargs)


def register(id, entry_point, **kwargs):
    registry[id] = EnvSpec(id=id, entry_point=entry_point, **kwargs)


def spec(id):
    if id not in registry:
        raise error.Error("no registered environment %r" % id)
    return registry[id]


def make(id, **kwargs):
    s = id if isinstance(id, EnvSpec) else spec(id)
    module, name = s.entry_point.split(":")
    env = getattr(importlib.import_module(module), name)(**dict(s.kwargs, **kwargs))
    env.unwrapped.spec = s
    return env
