//! The backend lifecycle, shared by every backend so they all obey the same transitions.

use super::BackendError;

/// Lifecycle states (after ros2_control's managed nodes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Lifecycle {
    /// Created, nothing allocated or connected.
    Unconfigured,
    /// Configured; axes unpowered. States can be read.
    Inactive,
    /// Axes powered and following setpoints.
    Active,
    /// A fault stopped the axes; `reset_fault` returns to Inactive.
    Fault,
}

/// The transition rules, embedded in each backend.
#[derive(Debug, Clone)]
pub struct LifecycleMachine {
    backend: String,
    state: Lifecycle,
}

impl LifecycleMachine {
    /// A machine in `Unconfigured` for the backend named `backend`.
    pub fn new(backend: &str) -> Self {
        Self {
            backend: backend.to_string(),
            state: Lifecycle::Unconfigured,
        }
    }

    /// The current state.
    pub fn state(&self) -> Lifecycle {
        self.state
    }

    fn transition(
        &mut self,
        action: &'static str,
        from: Lifecycle,
        to: Lifecycle,
    ) -> Result<(), BackendError> {
        if self.state != from {
            return Err(self.refuse(action));
        }
        self.state = to;
        Ok(())
    }

    /// The error for `action` in the current state.
    pub fn refuse(&self, action: &'static str) -> BackendError {
        BackendError::Lifecycle {
            backend: self.backend.clone(),
            action,
            state: self.state,
        }
    }

    /// Unconfigured -> Inactive.
    pub fn configure(&mut self) -> Result<(), BackendError> {
        self.transition("configure", Lifecycle::Unconfigured, Lifecycle::Inactive)
    }

    /// Inactive -> Active.
    pub fn enable(&mut self) -> Result<(), BackendError> {
        self.transition("enable", Lifecycle::Inactive, Lifecycle::Active)
    }

    /// Active -> Inactive.
    pub fn disable(&mut self) -> Result<(), BackendError> {
        self.transition("disable", Lifecycle::Active, Lifecycle::Inactive)
    }

    /// Fault -> Inactive.
    pub fn reset_fault(&mut self) -> Result<(), BackendError> {
        self.transition("reset a fault", Lifecycle::Fault, Lifecycle::Inactive)
    }

    /// Any state -> Fault.
    pub fn fault(&mut self) {
        self.state = Lifecycle::Fault;
    }

    /// Ok when states may be read (Inactive or Active).
    pub fn check_read(&self) -> Result<(), BackendError> {
        match self.state {
            Lifecycle::Inactive | Lifecycle::Active => Ok(()),
            _ => Err(self.refuse("read")),
        }
    }

    /// Ok when setpoints may be written (Active).
    pub fn check_write(&self) -> Result<(), BackendError> {
        match self.state {
            Lifecycle::Active => Ok(()),
            _ => Err(self.refuse("write")),
        }
    }
}
