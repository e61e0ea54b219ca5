"""The flight request (cosim/api/request.py, docs/api.md#flight-options): one record of a
flight's options with its defaults written once. The same request given to fly, compare and
regress flies the same flight (its stop time, link and master honoured by each); an option
no flight has is a TypeError naming it; a campaign and a calibration refuse the options only a
single flight has, with nothing written; the command line builds the request from its options."""
import json

import pytest

from cosim import api
from cosim.api.calibrate import calibrate
from cosim.api.errors import UsageError
from cosim.api.request import SINGLE_FLIGHT, FlightRequest
from cosim.cli import _request, parser

QUIET = {"log": lambda line: None}


def test_one_request_flies_the_same_flight_in_fly_compare_and_regress(tmp_path, fmus):
    request = FlightRequest(stop_time=0.3, link="free-running", master="fmpy", figures=False, report=False, **QUIET)
    # free-running at Ts = 4 ms needs 192,500 baud: the scenario is the paper's at 460,800
    from cosim import scenario
    s = scenario.load("paper")
    s.link.baud = 460800.0
    one = api.fly(s, "hinf", tmp_path / "fly", request)
    c = api.compare(s, ["hinf"], out=tmp_path / "compare", request=request)
    r = api.regress(s, tmp_path / "ref.csv", request, controller="hinf", update=True, out=tmp_path / "regress")
    records = [json.loads((f / "run.json").read_text()) for f in (one.folder, c.runs["hinf"].folder, r.folder)]
    for record in records:
        assert record["simulated_until"] == pytest.approx(0.3)
        assert record["link"]["mode"] == "free-running" and record["master"]["used"] == "fmpy"
        assert record["indexes"] == records[0]["indexes"]
    assert not list(one.folder.glob("figures")) and not (one.folder / "report.html").exists()


def test_keywords_set_the_requests_fields_and_an_unknown_one_is_named(tmp_path):
    base = FlightRequest(stop_time=1.0)
    assert FlightRequest.of("fly", base, master="fmpy") == FlightRequest(stop_time=1.0, master="fmpy")
    with pytest.raises(TypeError, match="'stop_tme'"):
        api.fly("paper", "hinf", tmp_path, stop_tme=1.0)
    with pytest.raises(TypeError, match="FlightRequest"):
        api.compare("paper", ["hinf"], out=tmp_path, request={"stop_time": 1.0})
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("option", SINGLE_FLIGHT)
def test_a_campaign_and_a_calibration_refuse_what_only_a_single_flight_does(tmp_path, option):
    value = {"stop_time": 1.0, "link": "free-running", "target": "qemu", "master": "fmpy", "board_timeout": 1.0,
             "observers": [object()]}[option]
    with pytest.raises(UsageError, match=option):
        api.campaign("robustness", tmp_path, engine="local", **{option: value})
    with pytest.raises(UsageError, match=option):
        calibrate("fit-arm-weights", tmp_path, engine="local", **{option: value})
    assert list(tmp_path.iterdir()) == []


def test_the_command_line_builds_the_request_of_its_options():
    args = parser().parse_args(["run", "paper", "--stop-time", "2", "--link", "free-running", "--master", "fmpy",
                                "--no-figures", "--no-report", "--quiet"])
    request = _request(args)
    assert (request.stop_time, request.link, request.master, request.figures, request.report, request.progress) == \
        (2.0, "free-running", "fmpy", False, False, False)
    campaign = _request(parser().parse_args(["campaign", "robustness", "--no-figures"]))
    campaign.refuse_for_many_runs("campaign")      # what the campaign command can be given, it takes
    assert campaign.figures is False and campaign.target == "host"
