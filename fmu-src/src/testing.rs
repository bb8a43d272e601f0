//! A tiny model for the export layer's own tests: input `x`, outputs `y` = `y_again` = 2 x
//! (computed only in `update_outputs`, which counts its calls), and a step that panics on
//! purpose when `x` exceeds [`PANIC_ABOVE`]. Under Model Exchange it integrates `x` into the
//! state `s`, with an event indicator `1 - s`.

use crate::model::{Causality, DefaultExperiment, FmuModel, ModelInfo, Variable};
use crate::state::{StateError, StateReader, StateWriter};

/// An input above this makes `do_step` panic.
pub const PANIC_ABOVE: f64 = 100.0;

#[derive(Clone, Default)]
pub struct Doubler {
    pub x: f64,
    pub y: f64,
    pub s: f64,
    pub updates: u32,
}

static INFO: ModelInfo = ModelInfo {
    model_name: "Doubler",
    model_identifier: "Doubler",
    description: "test model",
    version: "0",
    author: "tests",
    default_experiment: DefaultExperiment {
        start_time: 0.0,
        stop_time: 1.0,
        tolerance: 1e-6,
        step_size: 1e-3,
    },
    documentation_html: "",
    state_version: 1,
    model_exchange: true,
    early_return: false,
};

type V = Variable<Doubler>;
static VARIABLES: [V; 6] = [
    V::real("x", Causality::Input, "input (1)", |m| m.x).set_real(|m, v| m.x = v),
    V::real("y", Causality::Output, "2 x (1)", |m| m.y),
    V::real("y_again", Causality::Output, "2 x again (1)", |m| m.y),
    V::real("s", Causality::Local, "integral of x (1)", |m| m.s).state(1.0, |m, v| m.s = v),
    V::real("der(s)", Causality::Local, "x (1)", |m| m.x).derivative_of("s"),
    V::real("one_less_s", Causality::Local, "1 - s (1)", |m| 1.0 - m.s).event_indicator(),
];

impl FmuModel for Doubler {
    fn info() -> &'static ModelInfo {
        &INFO
    }
    fn variables() -> &'static [Variable<Self>] {
        &VARIABLES
    }
    fn new() -> Self {
        Self::default()
    }
    fn initialize(&mut self) -> Result<(), String> {
        Ok(())
    }
    fn do_step(&mut self, _: f64, _: f64) -> Result<(), String> {
        assert!(self.x <= PANIC_ABOVE, "deliberate failure inside the model");
        Ok(())
    }
    fn update_outputs(&mut self) {
        self.y = 2.0 * self.x;
        self.updates += 1;
    }
    fn write_state(&self, out: &mut StateWriter) {
        out.f64(self.s);
    }
    fn read_state(&mut self, input: &mut StateReader<'_>) -> Result<(), StateError> {
        self.s = input.f64("s")?;
        Ok(())
    }
}
