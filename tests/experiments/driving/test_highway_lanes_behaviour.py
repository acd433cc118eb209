"""Highway lanes: a lateral position off the road is clipped to the nearest lane of the road."""

import numpy as np

from peg_utils.experiments.driving import env as hw


def test_lane_of_clips_positions_beyond_the_road_to_its_outer_lanes():
    top = 3 * hw.LANE_WIDTH
    y = np.array([-1.0, 0.0, 0.5 * hw.LANE_WIDTH, 2.5 * hw.LANE_WIDTH, top, top + 5.0])
    assert hw.lane_of(y, 3).tolist() == [0, 0, 0, 2, 2, 2]
    assert hw.lane_of(top + 5.0, 3) == 2  # scalar too


def test_a_vehicle_in_the_outer_lane_leads_an_ego_just_beyond_the_road_edge():
    """The ego slightly past the left edge is still in the leftmost lane for the lead search."""
    top = 3 * hw.LANE_WIDTH
    gap, k = hw.lead_vehicle(0.0, top + 0.5, [30.0], [2], 3)
    assert k == 0 and gap == 30.0 - hw.VEHICLE_LENGTH
