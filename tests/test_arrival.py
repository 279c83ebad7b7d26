"""What a squad does once it has arrived (``on_arrival``): hover, an obstacle to the others, or land
and leave the airspace (docs/scenario-format.md)."""

import numpy as np
import pytest

import swarmnav

FORMATION_KEYS = ("sigma_before", "sigma_after", "mean_leader_distance", "mean_spacing_error_m",
                  "mean_spacing_error_after_m", "stalled_s", "longest_stall_s")  # fmt: skip


def _through_a_parked_drone(on_arrival: str) -> swarmnav.Result:
    # drone 1 (a squad of its own) starts at its destination; drone 2 flies straight (`direct`)
    # through that spot to its own destination beyond it (a contact that does not stop it: `pass`)
    scn = swarmnav.load_scenario(
        "open",
        [
            "destination=null",
            "swarm.count=2",
            "swarm.squad_size=1",
            "swarm.positions=[[100, 250], [20, 250.2]]",
            "destinations={points: [[100, 250], [300, 250]]}",
            f"on_arrival={on_arrival}",
            "record_beams=[2]",
            "duration=40",
            "collisions.drone=pass",
        ],
    )
    return swarmnav.simulate(scn, controller="direct", seed=0)


@pytest.mark.parametrize("on_arrival", ["hover", "land"])
def test_a_landed_drone_is_out_of_the_airspace_and_a_hovering_one_is_not(on_arrival):
    result = _through_a_parked_drone(on_arrival)
    t = result.trajectory
    drone, mode = (t.column(c).to_numpy(zero_copy_only=False) for c in ("drone", "mode"))
    x, y = (t.column(c).to_numpy() for c in ("x", "y"))
    parked = drone == 1
    assert result.metrics["all_arrived"] and result.metrics["arrived"] == 2
    beams = np.stack(result.beams.column("ranges").to_numpy(zero_copy_only=False))
    # drone 2 flew through drone 1's spot either way (direct does not avoid)
    assert np.abs(y[drone == 2] - 250.0).max() < 0.5 and x[drone == 2].max() > 250.0
    if on_arrival == "land":
        assert set(mode[parked][1:]) == {"landed"}
        assert result.metrics["drone_collisions"] == 0
        assert not np.isfinite(beams).any()  # an empty arena once drone 1 is down
    else:
        assert "landed" not in set(mode)
        assert result.metrics["drone_collisions"] == 1
        assert np.isfinite(beams).any()
    # a parked drone stays where it arrived, hovering or landed
    assert np.ptp(x[parked]) < 1e-9 and np.ptp(y[parked]) < 1e-9


def test_a_squad_lands_all_at_once_and_stays_down():
    scn = swarmnav.load_scenario("fleet", ["swarm.count=20", "obstacle_field.count=5", "on_arrival=land"])
    result = swarmnav.simulate(scn, seed=3, record_every=1)
    hover = swarmnav.simulate(swarmnav.load_scenario("fleet", ["swarm.count=20", "obstacle_field.count=5"]), seed=3)
    assert result.metrics["all_arrived"] and hover.metrics["all_arrived"]
    landed_at: dict[int, float] = {}
    arrived_at: dict[int, float] = {}
    for event in result.events:
        if event["event"] == "mode" and event.get("to") == "landed":
            landed_at[event["drone"]] = event["t"]
        elif event["event"] == "arrival":
            arrived_at[event["drone"]] = event["t"]
    assert len(arrived_at) == 20
    t = result.trajectory
    drone, mode, time_ = (t.column(c).to_numpy(zero_copy_only=False) for c in ("drone", "mode", "t"))
    x, y = (t.column(c).to_numpy() for c in ("x", "y"))
    last_squad_lands_at_the_end = 0
    for squad in range(4):
        members = range(5 * squad + 1, 5 * squad + 6)
        if not any(d in landed_at for d in members):
            # the last squad lands on the run's last step, after its last record
            last_squad_lands_at_the_end += 1
            continue
        assert len({landed_at[d] for d in members}) == 1, squad  # the squad together
        assert all(landed_at[d] >= arrived_at[d] for d in members)
        for d in members:
            down = (drone == d) & (time_ >= landed_at[d])
            assert set(mode[down]) == {"landed"}
            assert np.ptp(x[down]) < 1e-9 and np.ptp(y[down]) < 1e-9
    assert last_squad_lands_at_the_end <= 1


def test_a_squad_is_measured_until_it_arrives_whether_it_then_hovers_or_lands():
    # up to the first squad's arrival the two runs are the same; what it does after must not
    # change its measures (a squad hovering in place counted as formation kept, 2026-12-21)
    formed = 0
    for seed in (1, 2, 3):
        runs = {}
        for on_arrival in ("hover", "land"):
            overrides = ["swarm.count=20", "obstacle_field.count=5", f"on_arrival={on_arrival}"]
            scn = swarmnav.load_scenario("fleet", overrides)
            runs[on_arrival] = swarmnav.simulate(scn, seed=seed).metrics
        squads = runs["hover"]["squads"]
        first = min(squads, key=lambda k: squads[k]["time_to_destination_s"])
        assert squads[first]["time_to_destination_s"] < runs["hover"]["time_to_destination_s"] - 5.0
        formed += squads[first]["formation_kept_fraction"] is not None
        assert runs["land"]["squads"][first] == squads[first], seed
        for drone in squads[first]["drones"]:
            hover, land = (runs[r]["per_drone"][str(drone)] for r in ("hover", "land"))
            for key in FORMATION_KEYS:  # the path and the energy go on while it hovers
                assert land[key] == hover[key], (seed, drone, key)
    assert formed >= 1
