use wormesh_core::analysis::summarize;
use wormesh_core::{Formation, Gait, GaitSpec};
use wormesh_sim::*;
fn main() {
    let f = Formation::imc();
    let args: Vec<String> = std::env::args().collect();
    let mut spec = wormesh_core::gait::presets::spec("g", &args[1]).unwrap();
    for s in &args[2..] { if s.contains('=') { spec.set(s).unwrap(); } }
    let g = Gait::resolve(&spec, &f).unwrap();
    let _ = GaitSpec::default();
    let terrain = TerrainSpec::default().build().unwrap();
    let t0 = std::time::Instant::now();
    let model = BodyModel::build(&f, &g, 64, 20);
    let tb = t0.elapsed().as_secs_f64();
    let cfg = SimConfig { eps_min: std::env::var("WM_EPS").ok().and_then(|v| v.parse().ok()).unwrap_or(1e-9), dt: std::env::var("WM_DT").ok().and_then(|v| v.parse().ok()), cycles: std::env::var("WM_CYCLES").ok().and_then(|v| v.parse().ok()).unwrap_or(3.0), ..Default::default() };
    let mut sim = Simulation::new(&f, &g, terrain.as_ref(), &model, cfg).unwrap();
    while !sim.done() { if let Err(e) = sim.step() { println!("{e}"); break; } }
    let ts = t0.elapsed().as_secs_f64() - tb;
    let s = summarize(&sim.trajectory, g.period(), 1).unwrap();
    println!("{}: v_x {:.4} v_y {:.4} mm/s, heading/cycle {:.4} deg, build {:.3}s sim {:.3}s ({:.0}x RT), slip {:.3}, N {:?}, depth {:.3} mm, contacts {:?}, fit {:.2e}",
      g.name, s.v_x*1e3, s.v_y*1e3, s.heading_per_cycle.to_degrees(), tb, ts, sim.time()/ts, sim.stats.slip_ratio(), sim.stats.normal_range, sim.stats.max_depth*1e3, sim.stats.contacts_range, model.fit_error);
    for (n, d) in &s.per_cycle_displacement { if ["M12","M32","M22"].contains(&n.as_str()) { print!("{n} {:.2} mm  ", d*1e3); } }
    println!();
}
