"""The seed's claims that the report sets beside our numbers: what the dissertation says, where, and its number.

Each claim names the study whose claims.json holds our finding under the same id (maneuvers/studies/*.py); the
report (viz/report.py) takes "ours" from there and never from this file. `seed_value` is the seed's number where
it states one (percent change BA vs OE, negative = BA lower), for the "difference" column; `why` is the standing
explanation of where a difference can come from, written once here and shown beside the verdict.
"""
from dataclasses import dataclass


@dataclass(frozen=True)
class Claim:
    id: str                   # key in the study's claims.json
    study: str                # the study directory that holds it
    where: str                # seed section / figure
    statement: str            # the seed's claim, in its words where short
    seed_value: float = None  # the seed's number, if it gives one (unit: `unit`)
    unit: str = ""
    why: str = ""             # where a difference can come from


SEED = "Seed (the dissertation)"
AUX = ("the auxiliary roll stiffness (axle/trailing arms) sets how much roll stiffness the airsprings carry and so how "
       "much OE loses when its sides equalise: see the roll-stiffness budget and the sensitivity study")
VALVES = "the leveling valves' flow-area tables are assumed (the seed's Figure 4-15 is missing)"
PATH = "the seed's lane-change path (Figure 6-6) is missing: ours is a one-period sine of 0.15 g peak (and 0.4 Hz)"

CLAIMS = (
    Claim("ch5.validation", "ninedof", "§5.1.2, Fig. 5-2",
          "the multi-body model matches an independent integration of eq. 49-57 ('a perfect match')",
          why="our check: the MuJoCo rig against scipy solve_ivp (Radau) on the same equations"),
    Claim("ch5.jounce_charge", "ninedof", "§5.2, Fig. 5-9",
          "balanced: the valves act in opposition, charging the jounce side and purging the rebound side",
          why=VALVES),
    Claim("ch5.side_pressure_difference", "ninedof", "§5.2, Fig. 5-6",
          "a larger side-to-side drive-axle pressure difference with balanced than with OE", why=VALVES),
    Claim("ch5.front_rear_equal", "ninedof", "§5.2, Fig. 5-6/5-7",
          "balanced keeps front and rear drive-axle pressures (and forces) equal; OE does not",
          why="depends on the pipe lengths between the axles, which the seed does not print (assumed here)"),
    Claim("ch5.less_roll", "ninedof", "§5.2, Fig. 5-10", "balanced: a smaller maximum roll angle", why=AUX),
    Claim("ch5.less_pitch", "ninedof", "§5.2, Fig. 5-10", "balanced: less body pitch during the lateral maneuvers",
          why="pitch couples to roll only through the front/rear pressure split"),
    Claim("ch5.faster_return", "ninedof", "§5.2, Fig. 5-10",
          "balanced: the body returns to level faster once the lateral force ends", why=VALVES),
    Claim("ch6.lc_p2p", "ch6", "§6.3, Fig. 6-9",
          "single lane change at 35 mph: peak-to-peak roll 'reduced by nearly 8%' (BA/BA vs OE/OE)",
          -8.0, "%", why=f"{AUX}; {PATH}"),
    Claim("ch6.sc_peak", "ch6", "§6.3, Fig. 6-9",
          "steady cornering at 28 mph: maximum roll 'diminished by as much as 16.5%' (BA/BA vs OE/OE)",
          -16.5, "%", why=AUX),
    Claim("ch6.ranking", "ch6", "§6.3, Fig. 6-14/6-15",
          "ranking from best to worst: BA/BA, OE/BA, BA/OE, OE/OE",
          why="OE/BA before BA/OE needs the trailer's gain to exceed the tractor's; the fifth wheel couples them"),
    Claim("ch6.empty_little_effect", "ch6", "§6.3, Fig. 6-15",
          "with an empty trailer the balanced suspension's effect is 'not clearly apparent'",
          why="an empty trailer's overturning moment is small against its suspensions' roll stiffness"),
    Claim("ch6.jounce_charge", "ch6", "§6.3, Fig. 6-10",
          "balanced valves operate in opposition: one side inflated while the other purges", why=VALVES),
    Claim("ch6.side_pressure_difference", "ch6", "§6.3, Fig. 6-11",
          "steady cornering: balanced shows 'considerably larger side-to-side pressure differences'; OE sides "
          "'almost identical'", why="the OE loop joins left and right: they equalise in a steady turn"),
    Claim("ch6.front_rear_equal", "ch6", "§6.3, Fig. 6-11",
          "lane change: balanced minimises the pressure variation between front and back axles",
          why="depends on the pipe lengths between the axles (assumed here)"),
    Claim("ch6.antiroll_loop", "ch6", "§6.3, Fig. 6-12",
          "anti-roll moment vs roll: balanced does positive work (clockwise loop), OE negative (counter-clockwise)",
          why="the sign depends on the phase of the valve flows against roll: " + VALVES),
    Claim("ch6.larger_valve_flow", "ch6", "§6.3, Fig. 6-10", "the balanced leveling valves give larger flow rates",
          why=VALVES),
    Claim("budget.aux_share", "roll-budget", "sources: Fu & Cebon (2002)",
          "in air suspensions the auxiliary part is most (> 70 %) of an axle's roll stiffness", 70.0, "%",
          why="second-hand (the primary not read); our values are TruckSim's defaults"),
    Claim("budget.in_band", "roll-budget", "sources: SAE 922426 Table B-1",
          "measured per-axle suspension roll stiffness bands (air drive 2.6-5.8, air trailer 12-19, steer leaf "
          "1.2-3.5 kN m/deg)", why="second-hand transcription; TruckSim's 8500 N m/deg is not a measured value"),
    Claim("sens.seed_in_band", "sensitivity", "§6.3 against the sources",
          "do the seed's -8 % / -16.5 % fall inside what the measured band of auxiliary roll stiffness allows?",
          why=AUX),
    Claim("sens.default_vs_band", "sensitivity", "our default against the band",
          "the reductions at TruckSim's default against those over the measured band", why=AUX),
    Claim("sens.flow_capacity", "sensitivity", "§4.3 (Fig. 4-15 missing)",
          "how the reductions move with the leveling valves' flow capacity", why=VALVES),
    Claim("ride.dynamic_load_sharing", "ride", "abstract; §6.3 (not simulated on rough roads in the seed)",
          "balanced gives 'a better dynamic load sharing' among the axles",
          why="the seed infers it from lane-change pressures; ours: ISO 8608 roads, the drive tandem's share"),
    Claim("ride.equal_front_rear_pressure", "ride", "abstract; §6.3, Fig. 6-11",
          "balanced 'better equalizes the front and rear drive axle air pressures'",
          why="depends on the pipe lengths between the axles, which the seed does not print (assumed here)"),
    Claim("ride.pitch_control", "ride", "abstract; §6.3", "balanced gives better 'pitch control'",
          why="pitch couples to the pneumatics only through the front/rear pressure split"),
)
