//! Damper models the simulator can integrate with the car.

pub mod spencer;
