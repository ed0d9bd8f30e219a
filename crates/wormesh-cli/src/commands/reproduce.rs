//! `wormesh reproduce`: every paper case through the kinematic model and the engines, the
//! claims C1-C7 of DESIGN.md section 5 checked with the measured numbers, and the plots.

use crate::input::load_formation;
use crate::output::mm;
use crate::plot::{self, LinePlot, Plot, Series};
use crate::runner::{run, Outcome, Source};
use anyhow::{Context, Result};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::PathBuf;
use wormesh_core::gait::{presets, JointTargets};
use wormesh_core::kinematics::NoSlip;
use wormesh_core::{Formation, Gait};
use wormesh_sim::engine::rapier::Drive;
use wormesh_sim::{BodyModel, Mode};

/// Options of `wormesh reproduce`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Engines to run besides the kinematic model: `all` (both shape-engine modes and
    /// the rapier engine with servos), `shape` (quasi-static), `shape-inertial`, `rapier`
    /// or `rapier-firmware`.
    #[arg(long, default_value = "all")]
    pub engine: String,
    /// A formation: `imc` (default), `wormesh2-prototype` or a TOML file.
    #[arg(long, short = 'f')]
    pub formation: Option<String>,
    /// A terrain TOML file [default: flat ground, mu = 0.5, 20 N/mm].
    #[arg(long, short = 't')]
    pub terrain: Option<String>,
    /// Output directory for report.md and the plots.
    #[arg(long, default_value = "out/reproduce")]
    pub out: PathBuf,
}

/// A paper case: a preset, overrides, and what the paper shows.
struct Case {
    name: &'static str,
    preset: &'static str,
    sets: &'static [&'static str],
    paper: &'static str,
}

const CASES: &[Case] = &[
    Case { name: "fig9a", preset: "fig9a", sets: &[], paper: "Fig. 9a: omnidirectional, slightly curved; chain ends M32 and M12 travel 24.8 and 22.2 mm per cycle" },
    Case { name: "fig9d", preset: "fig9d", sets: &[], paper: "Fig. 9d: A_h pi/60 on first JMs, pi/64 on second: the path straightens" },
    Case { name: "fig9e", preset: "fig9e", sets: &[], paper: "Fig. 9e: beta = pi, motion transverse to the chains only" },
    Case { name: "pedal", preset: "pedal", sets: &[], paper: "Fig. 9f: A_h = 0, beta != pi: pedal wave, motion along the chains only" },
    Case { name: "sigma-flipped", preset: "fig9a", sets: &["sigma=1.5pi", "name=sigma-flipped"], paper: "Fig. 9f: sigma = 1.5 pi moves towards X > 0, sigma = 0.5 pi towards X < 0" },
    Case { name: "table2", preset: "table2", sets: &[], paper: "Table 2, Figs. 11-12 (prototype): straight, transverse, 2.5 mm/s" },
    Case { name: "table3", preset: "table3", sets: &[], paper: "Table 3, Figs. 13-14 (prototype): v_x = 4.13, v_y = 1.53 mm/s (200 mm in x, 100 mm in y)" },
    Case { name: "table4", preset: "table4", sets: &[], paper: "Table 4, Figs. 15-16 (prototype): turns, steering radius 1860 mm" },
];

/// Extra runs the claims need: (name, preset, overrides).
const EXTRA: &[(&str, &str, &[&str])] = &[
    (
        "table3-delta0.4",
        "table3",
        &["Delta=0.4pi", "name=table3-delta0.4"],
    ),
    (
        "table4-delta1-0.25",
        "table4",
        &["Delta1=0.25pi", "name=table4-delta1-0.25"],
    ),
];

fn gait(formation: &Formation, preset: &str, sets: &[&str]) -> Result<Gait> {
    let mut spec = presets::spec("preset", preset)?;
    for s in sets {
        spec.set(s)?;
    }
    Ok(Gait::resolve(&spec, formation)?)
}

/// Runs `wormesh reproduce`.
pub fn run_reproduce(args: &Args) -> Result<()> {
    let start = std::time::Instant::now();
    let formation = load_formation(args.formation.as_deref())?;
    let mut sources = vec![Source::Kinematics];
    match args.engine.as_str() {
        "all" => sources.extend([
            Source::Shape(Mode::QuasiStatic),
            Source::Shape(Mode::Inertial),
            Source::Rapier(Drive::Servo),
        ]),
        other => sources.push(Source::parse(other)?),
    }
    let terrain = crate::input::load_terrain(args.terrain.as_deref())?.build()?;
    let plots_dir = args.out.join("plots");
    std::fs::create_dir_all(&plots_dir)
        .with_context(|| format!("creating {}", plots_dir.display()))?;
    // Every (case, source) pair, in parallel.
    let mut jobs: Vec<(String, Gait, Source)> = Vec::new();
    for c in CASES {
        let g = gait(&formation, c.preset, c.sets)?;
        for &s in &sources {
            jobs.push((c.name.to_string(), g.clone(), s));
        }
    }
    for (name, preset, sets) in EXTRA {
        let g = gait(&formation, preset, sets)?;
        for &s in &sources {
            jobs.push((name.to_string(), g.clone(), s));
        }
    }
    eprintln!(
        "reproduce: {} runs on {} threads",
        jobs.len(),
        rayon::current_num_threads()
    );
    let results: Vec<Result<(String, Source, Outcome)>> = jobs
        .par_iter()
        .map(|(name, g, s)| {
            let cycles = match s {
                Source::Shape(Mode::Inertial) | Source::Rapier(_) => 3.0,
                _ => 5.0,
            };
            run(&formation, g, terrain.as_ref(), *s, &NoSlip, cycles, 1)
                .with_context(|| format!("{name} with the {}", s.label()))
                .map(|o| (name.clone(), *s, o))
        })
        .collect();
    let results: Vec<(String, Source, Outcome)> = results.into_iter().collect::<Result<_>>()?;
    let get = |name: &str, s: Source| {
        results
            .iter()
            .find(|r| r.0 == name && r.1 == s)
            .map(|r| &r.2)
    };

    let mut md = String::new();
    writeln!(
        md,
        "# wormesh reproduce: the WORMESH-II sidewinding paper\n"
    )?;
    writeln!(
        md,
        "Formation: {} (CM spacing {:.0} mm). Sources: {}. Velocities in the gait frame (y along the \
         active chains), mm/s; heading in degrees per cycle (counter-clockwise positive); chain ends: mean travel per \
         cycle of the first ends (P1, P3, P5) and the last ends (P2, P4, P6). Engines: 5 cycles (quasi-static) or 3 \
         (inertial), the first left out. Made by `wormesh reproduce`.\n",
        formation.name,
        formation.morphology.spacing() * 1e3,
        sources.iter().map(|s| s.label()).collect::<Vec<_>>().join(", ")
    )?;
    writeln!(md, "## Claims\n")?;
    let claims = claims(&sources, &get);
    for (id, held, text) in &claims {
        writeln!(
            md,
            "- **{id}** {}: {text}",
            if *held { "held" } else { "not held" }
        )?;
    }
    writeln!(md)?;
    for c in CASES {
        let g = gait(&formation, c.preset, c.sets)?;
        writeln!(
            md,
            "## {}\n\n{}. Paper: {}.\n",
            c.name, g.description, c.paper
        )?;
        writeln!(
            md,
            "| source | v_x | v_y | speed | direction (deg) | heading (deg/cycle) | turning radius (mm) | first ends (mm/cycle) | last ends (mm/cycle) | slip |"
        )?;
        writeln!(md, "|---|---|---|---|---|---|---|---|---|---|")?;
        for &s in &sources {
            if let Some(o) = get(c.name, s) {
                writeln!(
                    md,
                    "| {} | {:.3} | {:.3} | {:.3} | {:.1} | {:.4} | {} | {:.2} | {:.2} | {} |",
                    s.label(),
                    mm(o.v[0]),
                    mm(o.v[1]),
                    mm(o.speed()),
                    o.direction_deg(),
                    o.heading_per_cycle.to_degrees(),
                    o.turning_radius
                        .map(|r| format!("{:.0}", mm(r)))
                        .unwrap_or_else(|| "straight".into()),
                    mm(o.ends[0]),
                    mm(o.ends[1]),
                    o.slip
                        .map(|v| format!("{v:.2}"))
                        .unwrap_or_else(|| "-".into()),
                )?;
            }
        }
        let engine = sources
            .iter()
            .rev()
            .find(|s| matches!(s, Source::Shape(Mode::QuasiStatic)))
            .or(sources.last());
        if let Some(o) = engine.and_then(|&s| get(c.name, s)) {
            let stem = plots_dir.join(format!("{}_paths", c.name));
            let bodies: Vec<&str> = ["M11", "M13", "M31", "M33", "M22"]
                .into_iter()
                .filter(|b| o.trajectory.bodies.iter().any(|n| n == b))
                .collect();
            let title = format!(
                "{}: CM paths ({})",
                c.name,
                engine.map(|s| s.label()).unwrap_or("")
            );
            plot::write(&stem, &plot::paths(&title, &o.trajectory, &bodies))?;
            writeln!(md, "\n![{} paths](plots/{}_paths.png)\n", c.name, c.name)?;
        }
    }
    // Chain poses (Figs. 9b, 9c) and joint and motor angles.
    writeln!(md, "## Chain poses and joint angles\n")?;
    let fig9a = gait(&formation, "fig9a", &[])?;
    for (plane, file) in chain_pose_plots(&formation, &fig9a, &plots_dir)? {
        writeln!(md, "![fig9a chain, {plane}](plots/{file}.png)\n")?;
    }
    for name in ["fig9a", "table4"] {
        let g = gait(&formation, name, &[])?;
        let file = angle_plot(&formation, &g, &plots_dir)?;
        writeln!(md, "![{name} joint and motor angles](plots/{file}.png)\n")?;
    }
    writeln!(md, "Wall time {:.1} s.", start.elapsed().as_secs_f64())?;
    let report = args.out.join("report.md");
    std::fs::write(&report, md)?;
    for (id, held, text) in &claims {
        println!("{id} {}: {text}", if *held { "held" } else { "NOT held" });
    }
    println!(
        "wrote {} and plots in {} ({:.1} s)",
        report.display(),
        plots_dir.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

type Lookup<'a> = dyn Fn(&str, Source) -> Option<&'a Outcome> + 'a;

fn ratio(a: f64, b: f64) -> f64 {
    if b.abs() > 0.0 {
        a.abs() / b.abs()
    } else {
        f64::INFINITY
    }
}

/// C1-C7 with the measured figures; C1-C5 per source, C6 held by any engine.
fn claims<'a>(sources: &[Source], get: &Lookup<'a>) -> Vec<(String, bool, String)> {
    let mut out = Vec::new();
    let engines: Vec<Source> = sources
        .iter()
        .copied()
        .filter(|s| *s != Source::Kinematics)
        .collect();
    for &s in sources {
        let tag = s.label();
        let (
            Some(pedal),
            Some(e),
            Some(t2),
            Some(a),
            Some(flip),
            Some(t3),
            Some(t3b),
            Some(t4),
            Some(t4b),
        ) = (
            get("pedal", s),
            get("fig9e", s),
            get("table2", s),
            get("fig9a", s),
            get("sigma-flipped", s),
            get("table3", s),
            get("table3-delta0.4", s),
            get("table4", s),
            get("table4-delta1-0.25", s),
        )
        else {
            continue;
        };
        let c1 = ratio(pedal.v[0], pedal.v[1]);
        out.push((
            "C1".into(),
            c1 < 0.05 && pedal.v[1].abs() > 0.0,
            format!(
                "{tag}: pedal |v_x|/|v_y| = {c1:.2e} (v_y = {:.3} mm/s); held below 5 %",
                mm(pedal.v[1])
            ),
        ));
        let (c2a, c2b) = (ratio(e.v[1], e.v[0]), ratio(t2.v[1], t2.v[0]));
        out.push((
            "C2".into(),
            c2a < 0.05 && c2b < 0.05,
            format!("{tag}: |v_y|/|v_x| = {c2a:.2e} (fig9e), {c2b:.2e} (table2); held below 5 %"),
        ));
        out.push((
            "C3".into(),
            a.v[0] * flip.v[0] < 0.0,
            format!(
                "{tag}: v_x = {:.3} (sigma = 0.5 pi) and {:.3} mm/s (1.5 pi)",
                mm(a.v[0]),
                mm(flip.v[0])
            ),
        ));
        let angle = |o: &Outcome| o.v[0].abs().atan2(o.v[1].abs()).to_degrees();
        let both = t3.v[0].abs() > 0.05 * t3.speed() && t3.v[1].abs() > 0.05 * t3.speed();
        out.push((
            "C4".into(),
            both && angle(t3b) > angle(t3),
            format!(
                "{tag}: table3 v = ({:.3}, {:.3}) mm/s, {:.1} deg off the chains; with Delta = 0.4 pi {:.1} deg",
                mm(t3.v[0]),
                mm(t3.v[1]),
                angle(t3),
                angle(t3b)
            ),
        ));
        out.push((
            "C5".into(),
            t4.heading_per_cycle.abs() > 1e-4 && t4.ends[0] > t4.ends[1] && t4.heading_per_cycle.abs() > t4b.heading_per_cycle.abs(),
            format!(
                "{tag}: table4 turns {:.3} deg/cycle; first ends (A_h 0.192 pi) {:.1} vs last ends (0.048 pi) {:.1} mm/cycle; \
                 with a smaller difference (Delta1 = 0.25 pi) {:.3} deg/cycle",
                t4.heading_per_cycle.to_degrees(),
                mm(t4.ends[0]),
                mm(t4.ends[1]),
                t4b.heading_per_cycle.to_degrees()
            ),
        ));
    }
    // C6: fig9a curves slightly with unequal end travel, fig9d straighter.
    let mut c6_text = Vec::new();
    let mut c6 = false;
    for &s in &engines {
        if let (Some(a), Some(d)) = (get("fig9a", s), get("fig9d", s)) {
            let unequal =
                (a.ends[0] - a.ends[1]).abs() / (0.5 * (a.ends[0] + a.ends[1])).max(1e-12);
            let held = a.heading_per_cycle.abs() > 1e-3_f64.to_radians()
                && d.heading_per_cycle.abs() < a.heading_per_cycle.abs()
                && unequal > 0.01;
            c6 |= held;
            c6_text.push(format!(
                "{}: fig9a {:.4} deg/cycle, ends {:.2} / {:.2} mm ({:.1} % apart); fig9d {:.4} deg/cycle",
                s.label(),
                a.heading_per_cycle.to_degrees(),
                mm(a.ends[0]),
                mm(a.ends[1]),
                100.0 * unequal,
                d.heading_per_cycle.to_degrees()
            ));
        }
    }
    c6_text.push("paper: ends 24.8 / 22.2 mm (11 % apart), curved; fig9d straight. The engines are mirror-symmetric \
                  and the kinematic model has no such term (docs/simulation.md)".into());
    out.push(("C6".into(), c6, c6_text.join("; ")));
    // C7: the prototype's figures against each engine.
    for &s in &engines {
        let (Some(t2), Some(t3), Some(t4)) = (get("table2", s), get("table3", s), get("table4", s))
        else {
            continue;
        };
        let rel = |got: f64, want: f64| (got - want) / want;
        let errs = [
            rel(mm(t2.speed()), 2.5),
            rel(mm(t3.v[0].abs()), 4.13),
            rel(mm(t3.v[1].abs()), 1.53),
            rel(t4.turning_radius.map(mm).unwrap_or(f64::INFINITY), 1860.0),
        ];
        let held = errs.iter().all(|e| e.abs() <= 0.25);
        out.push((
            "C7".into(),
            held,
            format!(
                "{}: table2 {:.2} mm/s (paper 2.5, {:+.0} %); table3 v_x {:.2} ({:+.0} %), v_y {:.2} mm/s ({:+.0} %); \
                 table4 radius {:.0} mm (1860, {:+.0} %); held when all are within 25 %; the calibrated prototype: \
                 `--formation wormesh2-prototype --terrain examples/wormesh2-prototype-terrain.toml` (docs/calibration.md)",
                s.label(),
                mm(t2.speed()),
                100.0 * errs[0],
                mm(t3.v[0].abs()),
                100.0 * errs[1],
                mm(t3.v[1].abs()),
                100.0 * errs[2],
                t4.turning_radius.map(mm).unwrap_or(f64::INFINITY),
                100.0 * errs[3]
            ),
        ));
    }
    out
}

/// Poses of the chain through the centre CM over one cycle, XY and ZX planes (body frame).
fn chain_pose_plots(
    formation: &Formation,
    gait: &Gait,
    dir: &std::path::Path,
) -> Result<Vec<(&'static str, String)>> {
    let model = BodyModel::build(formation, gait, 64, 20);
    let centre = formation.centre_cell();
    let chain = formation
        .chains_along(gait.active)
        .find(|c| c.cells.contains(&centre))
        .map(|c| c.cells.clone())
        .unwrap_or_default();
    let label = chain
        .iter()
        .map(|&c| formation.cells()[c].name())
        .collect::<Vec<_>>()
        .join("-");
    let mut frame = wormesh_sim::body_model::Frame::default();
    let mut out = Vec::new();
    for (plane, file, axes) in [
        ("XY plane", "fig9a_chain_xy", (0usize, 1usize)),
        ("ZX plane", "fig9a_chain_zx", (0, 2)),
    ] {
        let mut series = Vec::new();
        for k in 0..8 {
            let t = gait.period() * k as f64 / 8.0;
            model.eval(t, &mut frame);
            let pts = chain
                .iter()
                .map(|&c| (frame.cms[c][axes.0] * 1e3, frame.cms[c][axes.1] * 1e3))
                .collect();
            series.push(Series {
                name: format!("t = {:.2} s", t),
                points: pts,
                mark_start: true,
            });
        }
        let plot = Plot::Lines(LinePlot {
            title: format!(
                "{}: chain {label} over one cycle, {plane} (body frame)",
                gait.name
            ),
            x_label: "X_b (mm)".into(),
            y_label: if axes.1 == 1 {
                "Y_b (mm)".into()
            } else {
                "Z (mm)".into()
            },
            series,
            equal_axes: axes.1 == 1,
        });
        plot::write(&dir.join(file), &plot)?;
        out.push((plane, file.to_string()));
    }
    Ok(out)
}

/// Joint angles (Eq. 1) of the first chain's JMs and their motor angles over two cycles.
fn angle_plot(formation: &Formation, gait: &Gait, dir: &std::path::Path) -> Result<String> {
    let chain = formation
        .chains_along(gait.active)
        .next()
        .map(|c| c.jms.clone())
        .unwrap_or_default();
    let mut series = Vec::new();
    for &k in &chain {
        let jm = &formation.jms()[k];
        let names = jm.joint_names();
        let samples = 200;
        let mut pitch = Vec::new();
        let mut yaw = Vec::new();
        let mut m1 = Vec::new();
        let mut m2 = Vec::new();
        for i in 0..=samples {
            let t = 2.0 * gait.period() * i as f64 / samples as f64;
            if let JointTargets::Active { pitch: p, yaw: y } = gait.targets(k, t) {
                pitch.push((t, p.to_degrees()));
                yaw.push((t, y.to_degrees()));
            }
            if let Some((a, b)) = gait.motor_targets(k, t) {
                m1.push((t, a.to_degrees() / wormesh_core::gait::GEAR_RATIO));
                m2.push((t, b.to_degrees() / wormesh_core::gait::GEAR_RATIO));
            }
        }
        series.push(Series {
            name: format!("{} pitch", names[0]),
            points: pitch,
            mark_start: false,
        });
        series.push(Series {
            name: format!("{} yaw", names[2]),
            points: yaw,
            mark_start: false,
        });
        series.push(Series {
            name: format!("{} phi1 / 4.8", jm.name),
            points: m1,
            mark_start: false,
        });
        series.push(Series {
            name: format!("{} phi2 / 4.8", jm.name),
            points: m2,
            mark_start: false,
        });
    }
    let file = format!("{}_angles", gait.name);
    let plot = Plot::Lines(LinePlot {
        title: format!(
            "{}: joint angles (per joint) and motor angles / 4.8 (per JM)",
            gait.name
        ),
        x_label: "t (s)".into(),
        y_label: "angle (deg)".into(),
        series,
        equal_axes: false,
    });
    plot::write(&dir.join(&file), &plot)?;
    Ok(file)
}
