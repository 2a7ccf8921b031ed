"""The fleet's rules, compiled with the core's (:mod:`arp_agent.core`): move conflicts
(:mod:`.conflicts`) and the step of every robot at once (:mod:`.step`)."""

from pathlib import Path

import arp_agent.core
from arp_agent.core.jit import register_sources

register_sources(Path(__file__).parent, Path(arp_agent.core.__file__).parent)
