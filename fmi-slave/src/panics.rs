//! Panics inside an fmi2 call: stopped at the ABI boundary and reported through the master's
//! logger, with their source location, instead of the standard library's report on the host's
//! stderr.
//!
//! The first fmi2 call installs a panic hook that stays silent for a panic raised inside an
//! fmi2 call on the same thread (a thread-local flag, set for the duration of the call, says
//! so) and hands every other panic to the hook that was installed before. In an FMU's shared
//! library the hook is that library's own (it links its own standard library), so the host's
//! panics never meet it; where the models are linked into a Rust program (tests, fuzzing),
//! the program's own panics are reported as they were.

use std::any::Any;
use std::cell::{Cell, RefCell};
use std::panic::{catch_unwind, AssertUnwindSafe, PanicHookInfo};
use std::sync::{Once, OnceLock};

thread_local! {
    /// Whether this thread is inside an fmi2 call of this library.
    static INSIDE: Cell<bool> = const { Cell::new(false) };
    /// Where the last silenced panic of this thread was raised.
    static LOCATION: RefCell<Option<String>> = const { RefCell::new(None) };
}

static HOOK: Once = Once::new();

/// The hook installed before this one.
type Hook = Box<dyn Fn(&PanicHookInfo<'_>) + Sync + Send + 'static>;
static PREVIOUS: OnceLock<Hook> = OnceLock::new();

/// The hook: silent inside an fmi2 call (it records the location), the previous hook otherwise.
/// A plain function, so that its box allocates nothing: in a shared library the hook lives in the
/// library's own standard library, and is dropped without being freed when the library unloads.
fn quiet_inside_calls(info: &PanicHookInfo<'_>) {
    if INSIDE.with(Cell::get) {
        let at = info.location().map(|l| format!("{}:{}", l.file(), l.line()));
        LOCATION.with(|slot| *slot.borrow_mut() = at);
    } else if let Some(previous) = PREVIOUS.get() {
        previous(info);
    }
}

fn install_hook() {
    HOOK.call_once(|| {
        let _ = PREVIOUS.set(std::panic::take_hook());
        std::panic::set_hook(Box::new(quiet_inside_calls));
    });
}

fn payload_text(payload: &(dyn Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_owned()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "(no message)".to_owned()
    }
}

/// Runs `body`, turning a panic into its message and location ("the model panicked: ... at
/// file:line"), reported by nothing else.
pub(crate) fn guarded<R>(body: impl FnOnce() -> R) -> Result<R, String> {
    install_hook();
    let outer = INSIDE.with(|inside| inside.replace(true));
    let outcome = catch_unwind(AssertUnwindSafe(body));
    INSIDE.with(|inside| inside.set(outer));
    outcome.map_err(|payload| {
        let at = LOCATION.with(|slot| slot.borrow_mut().take());
        let text = payload_text(payload.as_ref());
        match at {
            Some(at) => format!("the model panicked: {text} (at {at})"),
            None => format!("the model panicked: {text}"),
        }
    })
}
