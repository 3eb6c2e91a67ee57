//! The Co-Simulation state machine of spec 4.2.4 (figure "Calling sequence of Co-Simulation
//! C functions") and the set of states in which each function may be called.

/// The state of one instance. `StepInProgress` and `StepCanceled` exist in the spec only for
/// asynchronous steps; this crate's fmi2DoStep is synchronous (`canRunAsynchronuously=false`),
/// so they are never entered and fmi2CancelStep is always an illegal call.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepInProgress,
    StepFailed,
    StepCanceled,
    Terminated,
    /// After an fmi2Error of the model: only fmi2Get*, fmi2Reset, fmi2SetFMUstate (to go
    /// back to a saved state), fmi2FreeInstance and fmi2SetDebugLogging are allowed.
    Error,
    /// After fmi2Fatal: only fmi2FreeInstance.
    Fatal,
}

impl Phase {
    /// Every phase, in the order of their codes.
    const ALL: [Phase; 9] =
        [Instantiated, InitializationMode, StepComplete, StepInProgress, StepFailed, StepCanceled, Terminated, Error, Fatal];

    #[inline]
    const fn bit(self) -> u16 {
        1 << self as u16
    }

    /// The phase stored in a serialized state.
    pub(crate) fn code(self) -> u8 {
        self as u8
    }

    /// The inverse of [`Phase::code`].
    pub(crate) fn from_code(code: u8) -> Option<Phase> {
        Phase::ALL.into_iter().find(|p| p.code() == code)
    }
}

/// A set of phases.
#[derive(Debug, Clone, Copy)]
pub struct Mask(u16);

impl Mask {
    /// The empty set.
    pub const NONE: Mask = Mask(0);

    const fn of(phases: &[Phase]) -> Mask {
        let mut bits = 0;
        let mut i = 0;
        while i < phases.len() {
            bits |= phases[i].bit();
            i += 1;
        }
        Mask(bits)
    }

    /// Whether `phase` is in the set.
    #[inline]
    pub fn allows(self, phase: Phase) -> bool {
        self.0 & phase.bit() != 0
    }

    /// The phases of this set for which `keep` holds.
    pub fn filter(self, keep: impl Fn(Phase) -> bool) -> Mask {
        let bits = Phase::ALL.into_iter().filter(|&p| self.allows(p) && keep(p)).fold(0, |bits, p| bits | p.bit());
        Mask(bits)
    }
}

use Phase::*;

/// fmi2SetDebugLogging: any state after instantiation, before a fatal error.
pub const SET_DEBUG_LOGGING: Mask = Mask::of(&[
    Instantiated, InitializationMode, StepComplete, StepInProgress, StepFailed, StepCanceled, Terminated, Error,
]);
/// fmi2SetupExperiment and fmi2EnterInitializationMode.
pub const INSTANTIATED: Mask = Mask::of(&[Instantiated]);
/// fmi2ExitInitializationMode.
pub const INITIALIZATION_MODE: Mask = Mask::of(&[InitializationMode]);
/// fmi2Terminate.
pub const TERMINATE: Mask = Mask::of(&[StepComplete, StepFailed]);
/// fmi2Reset and the six FMU-state functions (spec 2.1.8).
pub const RESET: Mask =
    Mask::of(&[Instantiated, InitializationMode, StepComplete, StepFailed, StepCanceled, Terminated, Error]);
/// The phases an FMU state can be saved in (those of [`RESET`] that are ever entered), and so
/// the only ones a restored state may carry.
pub const RESTORABLE: Mask = Mask::of(&[Instantiated, InitializationMode, StepComplete, StepFailed, Terminated, Error]);
/// fmi2Get{Real,Integer,Boolean,String} and fmi2GetDirectionalDerivative.
pub const GET: Mask = Mask::of(&[InitializationMode, StepComplete, StepFailed, StepCanceled, Terminated, Error]);
/// fmi2Set{Real,Integer,Boolean,String} and fmi2SetRealInputDerivatives; which variables
/// may be set in which of these states is decided per variable (see `variables`).
pub const SET: Mask = Mask::of(&[Instantiated, InitializationMode, StepComplete]);
/// fmi2GetRealOutputDerivatives.
pub const GET_OUTPUT_DERIVATIVES: Mask = Mask::of(&[StepComplete, StepFailed, StepCanceled, Terminated, Error]);
/// fmi2DoStep.
pub const DO_STEP: Mask = Mask::of(&[StepComplete]);
/// fmi2CancelStep.
pub const CANCEL_STEP: Mask = Mask::of(&[StepInProgress]);
/// fmi2Get{,Real,Integer,Boolean,String}Status.
pub const GET_STATUS: Mask = Mask::of(&[StepComplete, StepInProgress, StepFailed, Terminated]);
