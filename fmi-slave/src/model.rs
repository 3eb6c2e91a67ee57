//! The trait a concrete Co-Simulation FMU implements.

use std::path::Path;

use model_description::ModelDescription;

use crate::bytes::{ByteReader, ByteWriter};
use crate::logging::LogSink;

/// What a model's communication step did (spec 4.2.2, fmi2DoStep return values).
#[derive(Debug, Clone, PartialEq)]
pub enum StepOutcome {
    /// The step reached `current_time + step_size`.
    Ok,
    /// The step reached its end, with a warning for the master.
    Warning(String),
    /// Only `[current_time, last_successful_time]` was computed (fmi2Discard; the instance
    /// goes to stepFailed, fmi2GetRealStatus(fmi2LastSuccessfulTime) reports the time).
    Discard { message: String, last_successful_time: f64 },
    /// As `Discard`, and the model asks to end the simulation (fmi2GetBooleanStatus(fmi2Terminated)
    /// reports true), e.g. a rotor that hit its stops and cannot go on.
    Terminate { message: String, last_successful_time: f64 },
    /// The model failed; the instance goes to the error state.
    Error(String),
    /// The model's computations are irreparably corrupted; only fmi2FreeInstance is allowed.
    Fatal(String),
}

/// A value a model refused in [`CoSimModel::set_reals`]: its value reference and why.
#[derive(Debug, Clone, PartialEq)]
pub struct Refused {
    pub vr: u32,
    pub reason: String,
}

/// A Co-Simulation model behind the generic fmi2 C ABI of this crate.
///
/// The generic layer checks call order, pointers, value references and the per-variable
/// set rules against [`CoSimModel::description`], so the model's getters and setters are
/// called only with value references of the right type that the table declares, and only
/// with values inside `[min, max]`.
pub trait CoSimModel: Sized {
    /// Everything that evolves or can be set: a restored state must continue bit-identically.
    type State: Clone;

    /// Builds the model in its just-instantiated state (all start values) from the FMU's
    /// `resources` folder (spec 2.1.5, fmi2Instantiate).
    fn instantiate(resources: &Path) -> Result<Self, String>;

    /// The GUID of the FMU whose `resources` folder this is, computed without building the model
    /// (a hash of the resource files), so that fmi2Instantiate refuses the modelDescription.xml
    /// of another FMU before the model's build, however long that takes.
    fn guid_of(resources: &Path) -> Result<String, String>;

    /// The variable table: the same value the exporter writes as modelDescription.xml
    /// (build both from one function of the machine file). Its `guid` is checked against
    /// the master's at fmi2Instantiate.
    fn description(&self) -> &ModelDescription;

    /// fmi2SetupExperiment (spec 2.1.6).
    fn setup_experiment(&mut self, _start_time: f64, _stop_time: Option<f64>, _tolerance: Option<f64>) -> Result<(), String> {
        Ok(())
    }

    /// fmi2EnterInitializationMode (spec 2.1.6).
    fn enter_initialization_mode(&mut self) -> Result<(), String> {
        Ok(())
    }

    /// The combinations of the parameters set so far (each value alone passed its range), checked
    /// by the generic layer at fmi2ExitInitializationMode before
    /// [`CoSimModel::exit_initialization_mode`]: an `Err`, which should name the values involved,
    /// is an fmi2Error that leaves the instance in Initialization Mode, so the master can correct
    /// a value and call fmi2ExitInitializationMode again. Nothing to check by default.
    fn check_parameters(&self) -> Result<(), String> {
        Ok(())
    }

    /// fmi2ExitInitializationMode (spec 2.1.6): compute what depends on the parameters.
    fn exit_initialization_mode(&mut self, log: &LogSink<'_>) -> Result<(), String>;

    /// fmi2DoStep (spec 4.2.2): advance from `current_time` by `step_size` (> 0, finite, at
    /// most [`CoSimModel::max_step_size`]).
    fn do_step(&mut self, current_time: f64, step_size: f64, log: &LogSink<'_>) -> StepOutcome;

    /// The longest communication step one fmi2DoStep takes (s), so that every call returns in
    /// bounded time: the generic layer refuses a longer step with fmi2Error and the instance
    /// stays usable, as for a step size that is not positive. No limit by default.
    fn max_step_size(&self) -> f64 {
        f64::INFINITY
    }

    /// Value of a Real variable (spec 2.1.7).
    fn get_real(&mut self, vr: u32) -> Result<f64, String>;

    /// Sets a Real variable (spec 2.1.7); an `Err` is reported as fmi2Error and leaves the
    /// instance's state unchanged.
    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), String>;

    /// Values of Real variables (fmi2GetReal): `out[k]` of `vrs[k]`, every reference a Real of
    /// the table. By default one [`CoSimModel::get_real`] each; a model overrides it
    /// to do once per call what every value would repeat.
    fn get_reals(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), String> {
        for (&vr, slot) in vrs.iter().zip(out) {
            *slot = self.get_real(vr)?;
        }
        Ok(())
    }

    /// Sets Real variables (fmi2SetReal): `values[k]` to `vrs[k]`, every pair accepted by the
    /// generic layer's checks. By default one [`CoSimModel::set_real`] each.
    fn set_reals(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), Refused> {
        for (&vr, &value) in vrs.iter().zip(values) {
            self.set_real(vr, value).map_err(|reason| Refused { vr, reason })?;
        }
        Ok(())
    }

    /// Value of an Integer variable.
    fn get_integer(&mut self, vr: u32) -> Result<i32, String> {
        Err(format!("the model has no Integer variable {vr}"))
    }

    /// Sets an Integer variable.
    fn set_integer(&mut self, vr: u32, _value: i32) -> Result<(), String> {
        Err(format!("the model has no Integer variable {vr}"))
    }

    /// Value of a Boolean variable.
    fn get_boolean(&mut self, vr: u32) -> Result<bool, String> {
        Err(format!("the model has no Boolean variable {vr}"))
    }

    /// Sets a Boolean variable.
    fn set_boolean(&mut self, vr: u32, _value: bool) -> Result<(), String> {
        Err(format!("the model has no Boolean variable {vr}"))
    }

    /// Value of a String variable.
    fn get_string(&mut self, vr: u32) -> Result<String, String> {
        Err(format!("the model has no String variable {vr}"))
    }

    /// Sets a String variable.
    fn set_string(&mut self, vr: u32, _value: &str) -> Result<(), String> {
        Err(format!("the model has no String variable {vr}"))
    }

    /// A copy of the state (fmi2GetFMUstate, spec 2.1.8; also taken right after
    /// instantiation so that fmi2Reset can return to it).
    fn save_state(&self) -> Self::State;

    /// Whether `state` may become this model's state at the communication point `time`
    /// (fmi2DeSerializeFMUstate, fmi2SetFMUstate): its structure fits this model (the lengths of
    /// its machine), every value the model evolves is finite, and the invariants between its
    /// fields hold (its own time is `time`). The generic layer checks the values of the
    /// parameters and inputs against their declared ranges after this, as for a set; an `Err`
    /// refuses the whole state with fmi2Error and leaves the instance as it was.
    fn check_state(&self, state: &Self::State, time: f64) -> Result<(), String>;

    /// Makes `state` the current state (fmi2SetFMUstate, fmi2Reset).
    fn restore_state(&mut self, state: &Self::State);

    /// Appends `state` to `out` (fmi2SerializeFMUstate); the generic layer adds the header.
    fn write_state(state: &Self::State, out: &mut ByteWriter);

    /// Reads what [`CoSimModel::write_state`] wrote (fmi2DeSerializeFMUstate).
    fn read_state(input: &mut ByteReader<'_>) -> Result<Self::State, String>;
}
