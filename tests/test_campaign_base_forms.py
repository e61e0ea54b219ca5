"""A campaign file's [base] in either TOML form, a factor that would silently replace a [base]
value, and the kind of file an error names (a calibration file is parsed as a campaign)."""
import re

import pytest

from cosim.calibration import fit_file
from cosim.campaign import definition
from cosim.campaign.definition import CampaignError

HEAD = 'name = "c"\nscenario = "paper"\nstop_time = 1.0\nruns = 1\n'
SETS = '[[factor]]\ntarget = "sensor.qd_noise"\ndistribution = "uniform"\nlow = 0.0\nhigh = 0.1\n'


def campaign(tmp_path, text):
    path = tmp_path / "c.toml"
    path.write_text(HEAD + text)
    return definition.load(path)


@pytest.mark.parametrize("base", ['[base]\n"sensor.qd_noise" = 0.01\n"controller.hinf.gamma" = 9.0\n',
                                  '[base]\nsensor = {qd_noise = 0.01}\ncontroller = {hinf = {gamma = 9.0}}\n',
                                  '[base.sensor]\nqd_noise = 0.01\n[base.controller.hinf]\ngamma = 9.0\n'])
def test_a_base_table_sets_the_same_values_as_targets_or_as_tables(tmp_path, base):
    c = campaign(tmp_path, base)
    assert c.base["sensor"]["qd_noise"] == [0.01] * 9 and c.base["controller"]["hinf"]["gamma"] == 9.0


def test_a_base_value_set_both_ways_is_refused(tmp_path):
    with pytest.raises(CampaignError, match="base.sensor.qd_noise: is set twice"):
        campaign(tmp_path, '[base]\n"sensor.qd_noise" = 0.01\nsensor = {qd_noise = 0.02}\n')


@pytest.mark.parametrize("base", ['"sensor.qd_noise" = 0.01', 'sensor = {qd_noise = 0.01}'])
@pytest.mark.parametrize("target", ["sensor.qd_noise", "sensor.qd_noise[3]"])
def test_a_factor_that_would_replace_a_base_value_is_refused_naming_both(tmp_path, base, target):
    with pytest.raises(CampaignError, match=re.escape(f"factor[0].target: '{target}' would replace "
                                                      "base.sensor.qd_noise's value in every run")):
        campaign(tmp_path, f"[base]\n{base}\n" + SETS.replace('"sensor.qd_noise"', f'"{target}"'))


def test_a_factor_on_a_vector_that_base_sets_one_element_of_is_refused_too(tmp_path):
    with pytest.raises(CampaignError, match=r"would replace base.start.q\[6\]'s value"):
        campaign(tmp_path, '[base]\n"start.q[6]" = 0.3\n[[factor]]\ntarget = "start.q"\ndistribution = "uniform"\n'
                           'low = 0.0\nhigh = 0.1\n')


def test_a_factor_that_scales_the_base_value_or_sets_another_is_accepted(tmp_path):
    c = campaign(tmp_path, '[base]\n"sensor.qd_noise" = 0.01\n' + SETS.replace('target = "sensor.qd_noise"',
                                                                               'target = "sensor.qd_noise"\nscale = true'))
    assert c.factors[0].scale and c.base["sensor"]["qd_noise"] == [0.01] * 9
    c = campaign(tmp_path, '[base]\n"sensor.q_noise" = 0.01\n' + SETS)
    assert c.base["sensor"]["q_noise"] == [0.01] * 9


def test_an_error_in_a_calibration_file_names_a_calibration_file(tmp_path):
    path = tmp_path / "fit.toml"
    path.write_text('name = "f"\nscenario = "paper"\nstop_time = 2.0\n[[factor]]\ntarget = "controller.winf.L9"\n'
                    'distribution = "uniform"\nlow = 1.0\nhigh = 2.0\n')
    with pytest.raises(CampaignError) as e:
        fit_file.load(path)
    assert str(e.value).startswith(f"calibration {path}: factor[0].target:") and "campaign" not in str(e.value)
    path.write_text(path.read_text().replace("L9", "L0[4]") + '[fit]\nrows = ["b9"]\n')
    with pytest.raises(CampaignError, match=re.escape(f"calibration {path}: fit.rows: expected")):
        fit_file.load(path)
