//! The project's models called in-process through [`CoSimModel`], without the C boundary: the
//! baseline of the FMI-overhead benchmark (`benches/cosim_overhead.rs`).

use crate::fmi2::{CoSimModel, ModelInfo, StepFailure};

/// Object-safe view of a [`CoSimModel`].
pub trait DirectModel {
    fn info(&self) -> ModelInfo;
    fn get_real(&mut self, vr: u32) -> Result<f64, String>;
    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), String>;
    fn set_integer(&mut self, vr: u32, value: i32) -> Result<(), String>;
    fn set_boolean(&mut self, vr: u32, value: bool) -> Result<(), String>;
    fn initialize(&mut self, start_time: f64) -> Result<(), String>;
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), StepFailure>;
}

impl<M: CoSimModel> DirectModel for M {
    fn info(&self) -> ModelInfo {
        M::info()
    }
    fn get_real(&mut self, vr: u32) -> Result<f64, String> {
        CoSimModel::get_real(self, vr)
    }
    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), String> {
        CoSimModel::set_real(self, vr, value)
    }
    fn set_integer(&mut self, vr: u32, value: i32) -> Result<(), String> {
        CoSimModel::set_integer(self, vr, value)
    }
    fn set_boolean(&mut self, vr: u32, value: bool) -> Result<(), String> {
        CoSimModel::set_boolean(self, vr, value)
    }
    fn initialize(&mut self, start_time: f64) -> Result<(), String> {
        CoSimModel::initialize(self, start_time)
    }
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), StepFailure> {
        let r = CoSimModel::do_step(self, t, h);
        // no logger here: drop the messages, as the FMU does with its categories off
        self.take_log();
        r
    }
}
