"""The fixed fuzzy inference system: Table 1's 27 rules with expert outputs, no learning."""

from __future__ import annotations

from arp_agent.config import FuzzyConfig
from arp_agent.core import decisions
from arp_agent.core.decisions import FIS
from arp_agent.core.fuzzy import rule_labels
from arp_agent.core.navigation import A1, A2
from arp_agent.core.world_arrays import rule_sets
from arp_agent.policies.base import Method, Percept

# The expert's outputs, rule by rule in Table 1's order (BL, CDD, CDC -> action). The paper does
# not publish them; ours charge only on a very low battery with the station not far and D not
# very near, or on a low battery when D is far and the station is very near (a top-up on the way).
EXPERT_TABLE: tuple[tuple[str, str, str, int], ...] = (
    ("VLB", "C", "C", A1),
    ("VLB", "C", "N", A1),
    ("VLB", "C", "F", A1),
    ("VLB", "N", "C", A2),
    ("VLB", "N", "N", A2),
    ("VLB", "N", "F", A1),
    ("VLB", "F", "C", A2),
    ("VLB", "F", "N", A2),
    ("VLB", "F", "F", A1),
    ("LB", "C", "C", A1),
    ("LB", "C", "N", A1),
    ("LB", "C", "F", A1),
    ("LB", "N", "C", A1),
    ("LB", "N", "N", A1),
    ("LB", "N", "F", A1),
    ("LB", "F", "C", A2),
    ("LB", "F", "N", A1),
    ("LB", "F", "F", A1),
    ("FB", "C", "C", A1),
    ("FB", "C", "N", A1),
    ("FB", "C", "F", A1),
    ("FB", "N", "C", A1),
    ("FB", "N", "N", A1),
    ("FB", "N", "F", A1),
    ("FB", "F", "C", A1),
    ("FB", "F", "N", A1),
    ("FB", "F", "F", A1),
)

if [row[:3] for row in EXPERT_TABLE] != rule_labels():
    raise AssertionError("EXPERT_TABLE rows must follow Table 1's rule order")


class FixedFuzzy(Method):
    """FIS: the same rule strengths and vote as FQL, with the expert's fixed outputs."""

    name = "fis"
    kind = FIS

    def __init__(self, fuzzy: FuzzyConfig) -> None:
        super().__init__()
        self.learner[0]["sets"] = rule_sets(fuzzy)
        self.learner[0]["outputs"] = [row[3] for row in EXPERT_TABLE]

    def act(self, percept: Percept) -> int:
        return decisions.fis_act(self.learner, percept[:3])
