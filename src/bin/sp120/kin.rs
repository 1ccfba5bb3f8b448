//! `sp120 kin` and `sp120 fk`.

use anyhow::Context;
use clap::Args;
use nalgebra::{Vector3, Vector6};
use serde::Serialize;
use sp120::kinematics::{forward, inverse, InverseJacobian, Pose, SliderVector};
use sp120::loads::{cockpit_joint_loads, CockpitMotion};

use crate::common::{parse_list, ModelArgs};

/// Arguments of `sp120 kin`.
#[derive(Debug, Args)]
pub struct KinArgs {
    /// The pose X,Y,Z,roll,pitch,yaw (m, rad; base frame, R = Rx Ry Rz).
    #[arg(long, allow_hyphen_values = true)]
    pose: String,
    /// The twist vx,vy,vz,wx,wy,wz (m/s, rad/s; base frame). Default: at rest.
    #[arg(long, allow_hyphen_values = true)]
    vel: Option<String>,
    /// The accelerations ax,ay,az,alpha_x,alpha_y,alpha_z (m/s^2, rad/s^2; base frame).
    #[arg(long, allow_hyphen_values = true)]
    acc: Option<String>,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    model: ModelArgs,
}

/// Arguments of `sp120 fk`.
#[derive(Debug, Args)]
pub struct FkArgs {
    /// The six slider positions p1,...,p6 along their rails (m).
    #[arg(long, allow_hyphen_values = true)]
    sliders: String,
    /// Newton-Raphson seed pose X,Y,Z,roll,pitch,yaw (default: the URDF's home pose).
    #[arg(long, allow_hyphen_values = true)]
    seed_pose: Option<String>,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    model: ModelArgs,
}

#[derive(Serialize)]
struct KinReport {
    pose: [f64; 6],
    sliders_m: [f64; 6],
    /// The slider rates of the --vel twist, J^-1 [v; w] (m/s).
    slider_velocities_m_s: [f64; 6],
    jacobian_inv: [[f64; 6]; 6],
    condition_number: f64,
    loads_n: [f64; 6],
    /// The smallest link-to-link clearance (m) and its links (1-based).
    min_link_clearance_m: f64,
    closest_links: [usize; 2],
}

#[derive(Serialize)]
struct FkReport {
    pose: [f64; 6],
    iterations: usize,
    residual_m: f64,
}

fn arr(v: &SliderVector) -> [f64; 6] {
    let mut a = [0.0; 6];
    a.copy_from_slice(v.as_slice());
    a
}

pub fn run_kin(args: &KinArgs) -> anyhow::Result<()> {
    let config = args.model.config()?;
    let platform = args.model.platform(&config)?;
    let pose = Pose::from_array(parse_list::<6>("pose", &args.pose)?);
    let vel = match &args.vel {
        Some(v) => parse_list::<6>("vel", v)?,
        None => [0.0; 6],
    };
    let acc = match &args.acc {
        Some(a) => parse_list::<6>("acc", a)?,
        None => [0.0; 6],
    };
    let ik = inverse(&platform, &pose)?;
    let j_inv = InverseJacobian::new(&platform, &ik)?;
    let condition_number = j_inv.condition_number();
    let j = j_inv.invert(config.kinematics.max_condition_number)?;
    let motion = CockpitMotion {
        pose,
        velocity_base: Vector3::new(vel[0], vel[1], vel[2]),
        omega_base: Vector3::new(vel[3], vel[4], vel[5]),
        accel_base: Vector3::new(acc[0], acc[1], acc[2]),
        alpha_base: Vector3::new(acc[3], acc[4], acc[5]),
    };
    let loads = cockpit_joint_loads(&platform, &j, &motion);
    sp120::kinematics::interference::check_links(&platform, &ik)
        .context("the pose is not physically reachable")?;
    let clearance = sp120::kinematics::interference::link_clearance(&platform, &ik);
    let mut jacobian_inv = [[0.0; 6]; 6];
    for (r, row) in jacobian_inv.iter_mut().enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            *v = j_inv.matrix[(r, c)];
        }
    }
    let report = KinReport {
        pose: pose.to_array(),
        sliders_m: arr(&ik.sliders_m),
        slider_velocities_m_s: arr(&j_inv.slider_rates(&Vector6::from(vel))),
        jacobian_inv,
        condition_number,
        loads_n: arr(&loads),
        min_link_clearance_m: clearance.distance_m,
        closest_links: [clearance.links.0 + 1, clearance.links.1 + 1],
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(());
    }
    println!("pose X,Y,Z (m) / roll,pitch,yaw (rad): {:?}", report.pose);
    println!("cond(J^-1) (2-norm): {condition_number:.4}");
    println!(
        "smallest link clearance: {:.4} m, links {} and {}",
        report.min_link_clearance_m, report.closest_links[0], report.closest_links[1]
    );
    println!();
    println!(
        "{:>6} {:>12} {:>12} {:>12} | J^-1 row: {:>9} {:>9} {:>9} {:>9} {:>9} {:>9}",
        "slider", "p (m)", "v (m/s)", "load (N)", "vx", "vy", "vz", "wx", "wy", "wz"
    );
    for i in 0..6 {
        let row = &report.jacobian_inv[i];
        println!(
            "{:>6} {:>12.6} {:>12.6} {:>12.2} | {:>19.4} {:>9.4} {:>9.4} {:>9.4} {:>9.4} {:>9.4}",
            i + 1,
            report.sliders_m[i],
            report.slider_velocities_m_s[i],
            report.loads_n[i],
            row[0],
            row[1],
            row[2],
            row[3],
            row[4],
            row[5]
        );
    }
    Ok(())
}

pub fn run_fk(args: &FkArgs) -> anyhow::Result<()> {
    let config = args.model.config()?;
    let platform = args.model.platform(&config)?;
    let sliders = SliderVector::from(parse_list::<6>("sliders", &args.sliders)?);
    let seed = match &args.seed_pose {
        Some(s) => Pose::from_array(parse_list::<6>("seed-pose", s)?),
        None => platform.cockpit.home,
    };
    sp120::kinematics::check_limits(&platform, &sliders)?;
    let sol = forward(&platform, &sliders, &seed, &config.kinematics)?;
    let report = FkReport {
        pose: sol.pose.to_array(),
        iterations: sol.iterations,
        residual_m: sol.residual_m,
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        let p = report.pose;
        println!(
            "X,Y,Z (m):            {:.9}, {:.9}, {:.9}",
            p[0], p[1], p[2]
        );
        println!(
            "roll,pitch,yaw (rad): {:.9}, {:.9}, {:.9}",
            p[3], p[4], p[5]
        );
        println!(
            "iterations: {}   residual: {:.3e} m",
            report.iterations, report.residual_m
        );
    }
    Ok(())
}
