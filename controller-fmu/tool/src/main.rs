//! Writes the controller's modelDescription.xml and packages `GimbalRateController.fmu`.

fn main() -> std::process::ExitCode {
    fmu_package::tool_main::<gimbal_rate_controller::ControllerFmu>()
}
