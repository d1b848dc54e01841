"""A sortie's nested plan parts are held to the plan's cross-field rules by the fuzzers too."""

from schemas import CROSS_FIELD_RULES, cross_field_rule


def test_a_sorties_vehicles_and_drop_follow_the_plans_cross_field_rules():
    assert all(cross_field_rule(loc) for loc in CROSS_FIELD_RULES)
    assert cross_field_rule("vehicles.3.vehicle.min_thrust_fraction")
    assert cross_field_rule("vehicles.12.payload.release")
    assert cross_field_rule("drop.risk.sample_flights")
    assert not cross_field_rule("vehicles.3.vehicle.mass_kg")
    assert not cross_field_rule("vehicles.x.payload.release")
    assert not cross_field_rule("risk.samples")
