//! Writes the plant's modelDescription.xml and packages `GimbalAzimuthPlant.fmu`.

fn main() -> std::process::ExitCode {
    fmu_package::tool_main::<gimbal_azimuth_plant::PlantFmu>()
}
