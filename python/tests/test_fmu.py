"""The controller FMU (`honker fmu controller`) in FMPy, an FMI importer written apart from the
project: valid against the standard, and stepped in a loop with the reference model it gives
the CLI's currents."""

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi3 import FMU3Slave  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

import honker  # noqa: E402

from test_honker import PAPER, cli  # noqa: E402


@pytest.fixture(scope="module")
def controller_fmu(tmp_path_factory):
    path = tmp_path_factory.mktemp("fmu") / "mrd.fmu"
    out = cli("fmu", "controller", "--scenario", PAPER, "--controller", "clipped-lq", "--out", str(path))
    assert out.returncode == 0, out.stderr
    return str(path)


def test_the_controller_fmu_is_valid_fmi_3(controller_fmu):
    assert validate_fmu(controller_fmu) == []
    md = read_model_description(controller_fmu)
    assert md.fmiVersion == "3.0"
    names = {v.name for v in md.modelVariables}
    assert {"damper_velocity_fl_mps", "seat_accel_rr_mps2", "current_fl_a", "force_rr_n"} <= names


def test_fmpy_stepping_the_fmu_with_the_reference_model_gives_the_clis_currents(controller_fmu):
    """FMPy steps the FMU at its communication step (the controller's), the inputs from the
    Python package's reference model, the FMU's forces back into it: the coil currents of
    `honker run --controller clipped-lq` to 1e-9 A."""
    md = read_model_description(controller_fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipped = extract(controller_fmu)
    fmu = FMU3Slave(
        guid=md.guid,
        unzipDirectory=unzipped,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName="mrd",
    )
    fmu.instantiate()
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    corners = ["fl", "fr", "rl", "rr"]
    inputs = [
        (k, [vr[f"{k.rsplit('_', 1)[0]}_{c}_{k.rsplit('_', 1)[1]}"] for c in corners])
        for k in honker.Controller.SENSORS
    ]
    currents_vr = [vr[f"current_{c}_a"] for c in corners]
    forces_vr = [vr[f"force_{c}_n"] for c in corners]
    sets = {"duration_s": 5.0}
    theirs = honker.run(PAPER, controller="clipped-lq", set=sets).timeseries
    vehicle = honker.ReferenceVehicle(PAPER, set=sets)
    dt = float(md.defaultExperiment.stepSize)
    t, ours = 0.0, []
    for _ in range(len(theirs)):
        s = vehicle.sensors()
        for k, refs in inputs:
            fmu.setFloat64(refs, [float(x) for x in s[k]])
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=dt)
        t += dt
        ours.append(fmu.getFloat64(currents_vr))
        vehicle.step(fmu.getFloat64(forces_vr))
    fmu.terminate()
    fmu.freeInstance()
    want = theirs[["i_fl_a", "i_fr_a", "i_rl_a", "i_rr_a"]].to_numpy()
    gap = np.max(np.abs(np.asarray(ours) - want))
    assert gap < 1e-9, gap
    assert np.max(want) > 0.1
