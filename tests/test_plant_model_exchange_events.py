"""Model Exchange between and at events: the floor's branch held in continuous-time mode and
taken at the event (FMI 2.0, 3.1: the right-hand side is smooth between events, a switch shows
in an event indicator and happens in event mode), entering the floor and leaving it."""
from me_states import QDD_Z, close as _close, derivatives_at, me, state


def event(plant):
    """An event at the current state, as an importer handles one: event mode, then back."""
    plant._call("enterEventMode")
    plant.enter_continuous_time_mode()


def test_entering_the_floor_changes_no_branch_until_the_event(fmus):
    above, inside = state(2e-3, -0.5), state(-3e-3, -0.5)     # inside: the spring-damper pushes 115 N
    with me(fmus, above) as plant:
        assert plant.event_indicators()[0] > 0
        plant.set_states(inside)
        assert plant.event_indicators()[0] < 0                  # the crossing shows...
        held = plant.derivatives()
        assert _close(held, derivatives_at(fmus, inside, ground_contact=False))   # ...but no force yet
        event(plant)
        taken = plant.derivatives()
    assert _close(taken, derivatives_at(fmus, inside))          # the branch of the state, after the event
    assert taken[QDD_Z] - held[QDD_Z] > 10                      # the floor's 115 N on a few kg


def test_leaving_the_floor_keeps_the_contact_branch_until_the_event(fmus):
    """The sibling: in the floor (pushing 15 N) then set above it, the spring-damper still acts
    (now pulling, -10 N: the branch's smooth continuation) until the event ends it."""
    inside, above = state(-3e-3, 0.0), state(2e-3, 0.0)
    with me(fmus, inside) as plant:
        assert plant.event_indicators()[0] < 0
        plant.set_states(above)
        assert plant.event_indicators()[0] > 0
        held = plant.derivatives()
        event(plant)
        taken = plant.derivatives()
    free = derivatives_at(fmus, above, ground_contact=False)
    assert _close(taken, free)
    assert held[QDD_Z] - free[QDD_Z] < -1                       # pulled down by the held spring
