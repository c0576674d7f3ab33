//! The native reference of the browser test (`web/test.sh`): `cargo run -p cosserat-web
//! --example native_hash -- SCENE STEPS` prints `STEPS HASH DT` for `SCENE` after `STEPS` steps
//! on the portable lane path (the path the wasm build takes, see the crate docs), with
//! `HASH` = [`cosserat_web::positions_hash`] as 16 hex digits and `DT` the time step (s).

use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (scene, steps) = match args.as_slice() {
        [scene, steps] => match steps.parse::<u32>() {
            Ok(n) => (scene.as_str(), n),
            Err(e) => {
                eprintln!("native_hash: STEPS `{steps}` is not a whole number: {e}");
                return ExitCode::from(2);
            }
        },
        _ => {
            eprintln!("usage: native_hash SCENE STEPS (e.g. native_hash stretch-release 1000)");
            return ExitCode::from(2);
        }
    };
    cosserat::set_portable_lanes(true);
    let mut core = match cosserat_web::Core::new(scene, None) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("native_hash: {e}");
            return ExitCode::FAILURE;
        }
    };
    if let Err(e) = core.step(steps) {
        eprintln!("native_hash: {scene}: {e}");
        return ExitCode::FAILURE;
    }
    let sim = core.sim();
    println!(
        "{} {:016x} {:e}",
        sim.state().step,
        cosserat_web::positions_hash(&sim.state().positions),
        sim.dt()
    );
    ExitCode::SUCCESS
}
