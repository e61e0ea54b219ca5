"""A Boolean travels with the FMU state: the plant's floor switch (ground_contact, its only
Boolean), saved on and restored into an instance set off, is on again, and the floor acts. The
continuation tests restore into an instance set the same way as the source, and an unsaved
Boolean reads 0 (off) from the zeroed state: they cannot tell."""
from cosim.loop.fmu_instance import FmuInstance
from test_fmu_state_continuation import restored

Z = 5                               # q = (phi, theta, psi, x, y, z, b1, b2, b3)


def saved_on(fmu):
    with FmuInstance(fmu) as source:
        source.initialize()                               # ground_contact on, its default
        assert source.get("ground_contact").tolist() == [True]
        state = source.slave.getFMUstate()
        data = source.slave.serializeFMUstate(state)
        source.slave.freeFMUstate(state)
    return data


def test_a_state_saved_with_the_floor_on_turns_it_on_in_an_instance_set_off(fmus):
    with restored(fmus["plant"], saved_on(fmus["plant"]), ground_contact=False) as copy:
        assert copy.get("ground_contact").tolist() == [True]
        copy.do_step(0.0, 0.5)                            # no thrust, from z = 0: on the floor
        assert copy.get("q")[Z] > -0.05, copy.get("q")


def test_without_the_state_the_instance_set_off_falls_through(fmus):
    """The sibling: the same instance not restored has no floor, so the check above can fail."""
    with FmuInstance(fmus["plant"]) as plant:
        plant.initialize(ground_contact=False)
        plant.do_step(0.0, 0.5)
        assert plant.get("q")[Z] < -0.5, plant.get("q")
