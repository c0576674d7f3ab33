//! The native reference of the browser test (`web/test.sh`): `cargo run -p cosserat-web
//! --example native_hash -- SCENE STEPS` prints `STEPS HASH DT` for `SCENE` after `STEPS` steps
//! on the portable lane path (the path the wasm build takes, see the crate docs), with
//! `HASH` = [`cosserat_web::positions_hash`] as 16 hex digits and `DT` the time step (s).
//! `native_hash SCENE STEPS SEGMENTS` runs the scene at SEGMENTS segments instead of its own;
//! the wall time of the steps goes to stderr (steps/s and the real-time factor, steps/s × dt:
//! the native single-thread rate the web page's rate compares with).

use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (scene, steps, segments) = match args.as_slice() {
        [scene, steps, rest @ ..] if rest.len() <= 1 => {
            let whole = |what: &str, s: &str| {
                s.parse::<u32>()
                    .map_err(|e| eprintln!("native_hash: {what} `{s}` is not a whole number: {e}"))
            };
            let Ok(n) = whole("STEPS", steps) else {
                return ExitCode::from(2);
            };
            let seg = match rest.first().map(|s| whole("SEGMENTS", s)) {
                None => None,
                Some(Ok(k)) => Some(k as usize),
                Some(Err(())) => return ExitCode::from(2),
            };
            (scene.as_str(), n, seg)
        }
        _ => {
            eprintln!(
                "usage: native_hash SCENE STEPS [SEGMENTS] (e.g. native_hash stretch-release 1000)"
            );
            return ExitCode::from(2);
        }
    };
    cosserat::set_portable_lanes(true);
    let mut core = match cosserat_web::Core::new(scene, segments) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("native_hash: {e}");
            return ExitCode::FAILURE;
        }
    };
    let start = std::time::Instant::now();
    if let Err(e) = core.step(steps) {
        eprintln!("native_hash: {scene}: {e}");
        return ExitCode::FAILURE;
    }
    let wall = start.elapsed().as_secs_f64();
    let sim = core.sim();
    let rate = f64::from(steps) / wall;
    eprintln!(
        "native_hash: {scene}, {} vertices: {steps} steps in {wall:.3} s = {rate:.0} steps/s = {:.2}x real time (one thread, portable lanes)",
        sim.n_vertices(),
        rate * sim.dt()
    );
    println!(
        "{} {:016x} {:e}",
        sim.state().step,
        cosserat_web::positions_hash(&sim.state().positions),
        sim.dt()
    );
    ExitCode::SUCCESS
}
