//! Containment of plugin panics: one generic wrapper, [`Contained`], the
//! host-side type through which the host holds every plugin of every
//! family.
//!
//! Every call the host makes into a plugin goes through
//! [`Contained::call`] or [`Contained::read`] with the answer to give if
//! the plugin has failed (zero wrench, no detection, no selection, a driver
//! fault). A panic is caught, its message kept, and from then on the plugin
//! is never called again; the runtime reads [`Contained::panic`] after each
//! tick and puts the rig in its safe state ([`crate::runtime::SafeStop`]).
//! A driver is dropped as soon as it panics ([`Contained::releasing`]), so
//! that it releases its device at once.
//!
//! Why the catch is not the host's own `catch_unwind`: a panic raised in a
//! shared object unwinds with that object's own copy of std, and the host's
//! `catch_unwind` treats it as a foreign exception and aborts. The wrapper
//! therefore runs each call through a [`Catch`] function taken where the
//! plugin was built, inside the factory that [`crate::register_plugin!`]
//! instantiates in the plugin's own crate: for a shared object that is its
//! copy of [`catch`], so its panics are caught by its own std. Catching
//! costs nothing until something panics, and nothing here allocates on the
//! tick path (the call is handed over as `&mut dyn FnMut()`).
//!
//! What a family must check of a plugin when it is built (a submodel's
//! declared parameters, for instance) is in `registry::family`.

use std::cell::OnceCell;
use std::panic::{catch_unwind, AssertUnwindSafe};

use super::PluginError;
use crate::plugin::{Fault, FaultKind, Link, LocalLink, RemoteLink};

/// The fault a driver or link reports once it has panicked.
pub const PANICKED: Fault = Fault::new(FaultKind::Panicked, "the plugin panicked");

/// Runs a call under `catch_unwind`; `Err` holds the panic's message. The
/// copy in the plugin's own crate is the one its [`Contained`] uses.
pub type Catch = fn(&mut dyn FnMut()) -> Result<(), String>;

/// Runs `f` under `catch_unwind`: in line for a `native` plugin, else
/// through `catch`, the plugin crate's own.
fn guarded<R>(native: bool, catch: Catch, f: impl FnOnce() -> R) -> Result<R, String> {
    if native {
        return catch_unwind(AssertUnwindSafe(f)).map_err(|payload| panic_text(&*payload));
    }
    let mut f = Some(f);
    let mut out = None;
    catch(&mut || {
        if let Some(f) = f.take() {
            out = Some(f());
        }
    })?;
    out.ok_or_else(|| "its catch did not run the call".to_string())
}

/// The [`Catch`] of the crate this is compiled into.
pub fn catch(call: &mut dyn FnMut()) -> Result<(), String> {
    catch_unwind(AssertUnwindSafe(call)).map_err(|payload| panic_text(&*payload))
}

/// The message of a caught panic: its text, if it carried one.
pub(crate) fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic with a non-text payload".into())
}

/// A plugin as the host holds it: every call caught by the plugin's own
/// crate, neutral answers once it has panicked.
pub struct Contained<T: ?Sized> {
    inner: Option<Box<T>>,
    catch: Catch,
    /// The plugin was compiled into this binary: its panics unwind with
    /// the host's own std, so a call is caught in line, without going
    /// through `catch` (one indirect call fewer on the tick path).
    native: bool,
    panic: OnceCell<String>,
    /// Drop the plugin as soon as it panics (a driver releases its device).
    release: bool,
}

impl<T: ?Sized> Contained<T> {
    /// Holds `inner`, catching its panics with `catch` (the plugin crate's).
    pub fn new(inner: Box<T>, catch: Catch) -> Self {
        Contained {
            inner: Some(inner),
            catch,
            native: false,
            panic: OnceCell::new(),
            release: false,
        }
    }

    /// Marks the plugin as compiled into this binary (the registry does, for
    /// a built-in kind), so that its calls are caught in line.
    pub fn native(mut self) -> Self {
        self.native = true;
        self
    }

    /// Drops the plugin as soon as it panics, so that a driver releases its
    /// device now (a hardware driver zeroes forces and closes in its
    /// `Drop`), not at the end of the run. A panic in that drop is
    /// swallowed: there is nothing left to do with the device.
    pub fn releasing(mut self) -> Self {
        self.release = true;
        self
    }

    /// The same plugin with its object replaced by `wrap(object)` (a test's
    /// spy or fault injector around a driver), caught as before.
    pub fn wrap(mut self, wrap: impl FnOnce(Box<T>) -> Box<T>) -> Self {
        self.inner = self.inner.take().map(wrap);
        self
    }

    /// Calls `f` on the plugin; `otherwise` if it panics now or did before.
    pub fn call<R>(&mut self, otherwise: R, f: impl FnOnce(&mut T) -> R) -> R {
        if self.panic.get().is_some() {
            return otherwise;
        }
        let Some(inner) = self.inner.as_deref_mut() else {
            return otherwise;
        };
        let caught = guarded(self.native, self.catch, || f(inner));
        match caught {
            Ok(out) => out,
            Err(message) => {
                let _ = self.panic.set(message);
                if self.release {
                    let catch = self.catch;
                    if let Some(plugin) = self.inner.take() {
                        let mut plugin = Some(plugin);
                        let _ = catch(&mut || drop(plugin.take()));
                    }
                }
                otherwise
            }
        }
    }

    /// Like [`Self::call`], for what reads the plugin.
    pub fn read<'a, R>(&'a self, otherwise: R, f: impl FnOnce(&'a T) -> R) -> R {
        if self.panic.get().is_some() {
            return otherwise;
        }
        let Some(inner) = self.inner.as_deref() else {
            return otherwise;
        };
        let caught = guarded(self.native, self.catch, || f(inner));
        match caught {
            Ok(out) => out,
            Err(message) => {
                let _ = self.panic.set(message);
                otherwise
            }
        }
    }

    /// The plugin itself, no longer contained (None once a driver that
    /// panicked was released): for code that calls a compiled-in plugin
    /// directly, such as a test or a benchmark, whose panics are then its
    /// own. The runtime never does this.
    pub fn into_inner(self) -> Option<Box<T>> {
        self.inner
    }

    /// The message of the panic the plugin raised, once it did.
    pub fn panic(&self) -> Option<&str> {
        self.panic.get().map(String::as_str)
    }

    /// Holds `other`, another object the same plugin made, with its catch.
    fn sibling<U: ?Sized>(&self, other: Box<U>) -> Contained<U> {
        Contained {
            native: self.native,
            ..Contained::new(other, self.catch)
        }
    }
}

/// The ends a contained link opened, each contained with the link's catch.
pub struct ContainedEnds {
    /// The local site's end.
    pub local: Option<Contained<dyn LocalLink>>,
    /// The remote site's end.
    pub remote: Option<Contained<dyn RemoteLink>>,
    /// The link runs on the wall clock.
    pub wall_clock: bool,
}

impl Contained<dyn Link> {
    /// Takes the link's ends ([`Link::into_ends`]); an error if it panics.
    pub fn into_ends(mut self) -> Result<ContainedEnds, PluginError> {
        let wall_clock = self.read(false, |l| l.wall_clock());
        let ends = match self.inner.take() {
            Some(link) if self.panic.get().is_none() => {
                guarded(self.native, self.catch, || link.into_ends())
                    .map_err(|message| self.panic.set(message))
                    .ok()
            }
            _ => None,
        };
        match ends {
            Some(ends) => Ok(ContainedEnds {
                local: ends.local.map(|l| self.sibling(l)),
                remote: ends.remote.map(|r| self.sibling(r)),
                wall_clock,
            }),
            None => Err(PluginError::Panicked {
                doing: "opening its ends",
                message: self.panic().unwrap_or("").to_string(),
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::sync::Arc;

    trait Counter {
        fn next(&mut self) -> u32;
        fn peek(&self) -> u32;
    }

    /// Counts up and panics at `fails_at`.
    struct Fragile {
        n: u32,
        fails_at: u32,
        dropped: Arc<AtomicUsize>,
    }

    impl Counter for Fragile {
        fn next(&mut self) -> u32 {
            self.n += 1;
            assert!(self.n != self.fails_at, "gave up at {}", self.n);
            self.n
        }
        fn peek(&self) -> u32 {
            self.n
        }
    }

    impl Drop for Fragile {
        fn drop(&mut self) {
            self.dropped.fetch_add(1, Ordering::SeqCst);
        }
    }

    fn fragile(fails_at: u32, dropped: &Arc<AtomicUsize>) -> Contained<dyn Counter> {
        let dropped = dropped.clone();
        Contained::new(
            Box::new(Fragile {
                n: 0,
                fails_at,
                dropped,
            }),
            catch,
        )
    }

    #[test]
    fn a_panic_is_kept_and_the_plugin_is_not_called_again() {
        // Through the plugin crate's catch, and caught in line (native).
        for native in [false, true] {
            let mut c = fragile(3, &Arc::default());
            if native {
                c = c.native();
            }
            assert_eq!(c.call(0, |p| p.next()), 1);
            assert_eq!(c.call(0, |p| p.next()), 2);
            assert_eq!(c.read(0, |p| p.peek()), 2);
            assert_eq!(c.panic(), None);
            assert_eq!(c.call(99, |p| p.next()), 99);
            assert_eq!(c.panic(), Some("gave up at 3"));
            // Never called again: its count stays where the panic left it.
            assert_eq!(c.call(99, |p| p.next()), 99);
            assert_eq!(c.read(77, |p| p.peek()), 77);
            assert!(c.into_inner().is_some_and(|p| p.peek() == 3));
        }
    }

    #[test]
    fn a_releasing_wrapper_drops_its_plugin_at_the_panic() {
        let dropped = Arc::default();
        let mut c = fragile(1, &dropped).releasing();
        assert_eq!(c.call(0, |p| p.next()), 0);
        assert_eq!(dropped.load(Ordering::SeqCst), 1);
        assert!(c.into_inner().is_none());
    }

    struct Unopenable;

    impl Link for Unopenable {
        fn into_ends(self: Box<Self>) -> crate::plugin::OpenEnds {
            panic!("no socket")
        }
    }

    #[test]
    fn a_link_that_panics_opening_its_ends_is_an_error() {
        let link: Contained<dyn Link> = Contained::new(Box::new(Unopenable), catch);
        let e = link.into_ends().err().unwrap();
        assert_eq!(
            e,
            PluginError::Panicked {
                doing: "opening its ends",
                message: "no socket".into()
            }
        );
        assert_eq!(e.to_string(), "it panicked opening its ends: no socket");
    }
}
