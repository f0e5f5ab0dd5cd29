//! Prints a preset's description as TOML (or JSON with `--json`): `cargo run --example
//! print_preset -- full-car-8dof`.
fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name = args.first().map(String::as_str).unwrap_or("full-car-8dof");
    let d = vehicle_models::preset(name)?;
    if args.iter().any(|a| a == "--json") {
        println!("{}", d.to_json_string()?);
    } else {
        println!("{}", d.to_toml_string()?);
    }
    Ok(())
}
