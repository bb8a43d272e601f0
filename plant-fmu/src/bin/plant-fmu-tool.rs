//! Writes the plant's modelDescription.xml and packages `GimbalAzimuthPlant.fmu`.

fn main() -> std::process::ExitCode {
    fmu_export::package::tool_main::<gimbal_azimuth_plant::PlantFmu>()
}
