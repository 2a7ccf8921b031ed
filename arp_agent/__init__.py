"""The single robot of the autonomous recharging problem (ARP).

A robot on a grid plans with artificial potential fields (APF), drains a battery per move, and
decides at every step between "go to the destination" (a1) and "go to the charging station" (a2)
with fuzzy Q-learning or one of the baselines. Nothing here knows about fleets.
"""
