//! [`EthercatBus`]: bring-up and the real-time cycle thread.
//!
//! One thread owns the SubDevice group from INIT to the end: it brings the bus up, reports
//! success, then exchanges process data at `t0 + k T` (absolute times, so lateness never
//! accumulates), sleeping to just before each deadline and spinning the rest. `exchange` hands it
//! the outputs and waits for the inputs of the next cycle, so the control loop is paced by the
//! bus. On drop the thread takes the bus back to INIT.

use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use ethercrab::subdevice_group::{DcConfiguration, HasDc, NoDc, Op, PreOpPdi};
use ethercrab::{DcSync, DefaultLock, MainDevice, SubDeviceGroup};
use futures_lite::future::block_on;

use super::{open, rt, EthercatError, Link, MAX_SUBDEVICES, PDI_LEN};
use crate::backend::cia402_drives::{BusError, ProcessBus};
use crate::backend::drives::DriveDescription;
use crate::backend::{CycleHealth, CycleTiming};
use crate::platform::AXES;

/// Jitter samples kept (about 3 hours at 100 Hz); later cycles are counted but not kept.
const MAX_JITTER_SAMPLES: usize = 1 << 20;

#[derive(Default)]
struct State {
    outputs: [Vec<u8>; AXES],
    inputs: [Vec<u8>; AXES],
    seq: u64,
    /// Frames whose outputs have been taken (the cycle thread counts them as it copies).
    started: u64,
    /// `started` when the control loop last returned.
    returned_started: Option<u64>,
    late_outputs: u64,
    stale: bool,
    late: bool,
    stop: bool,
    dead: Option<String>,
    cycles: u64,
    missed: u64,
    wkc_errors: u64,
    distributed_clocks: bool,
    jitter_ns: Vec<f32>,
    round_trip_ns: Vec<f32>,
}

struct Shared {
    state: Mutex<State>,
    cv: Condvar,
}

/// Six CiA 402 drives on an EtherCAT bus.
pub struct EthercatBus {
    link: Link,
    interface: String,
    period_s: f64,
    shared: Option<Arc<Shared>>,
    thread: Option<JoinHandle<()>>,
}

impl EthercatBus {
    /// A bus on `interface`; nothing is opened until the backend is configured.
    pub fn new(interface: &str) -> Self {
        Self::on(Link::Interface(interface.to_string()))
    }

    /// A bus on `link`; nothing is opened until the backend is configured.
    pub fn on(link: Link) -> Self {
        Self {
            interface: link.name().to_string(),
            link,
            period_s: 0.0,
            shared: None,
            thread: None,
        }
    }

    fn err(&self, reason: String) -> String {
        EthercatError::Bus {
            interface: self.interface.clone(),
            reason,
        }
        .to_string()
    }
}

impl Drop for EthercatBus {
    fn drop(&mut self) {
        if let Some(s) = &self.shared {
            if let Ok(mut st) = s.state.lock() {
                st.stop = true;
            }
            s.cv.notify_all();
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl ProcessBus for EthercatBus {
    fn name(&self) -> &str {
        "ethercat"
    }

    fn start(&mut self, d: &DriveDescription, period_s: f64) -> Result<(), BusError> {
        self.start_cycle(d, period_s).map_err(BusError::Master)
    }

    fn exchange(
        &mut self,
        outputs: &[Vec<u8>; AXES],
        inputs: &mut [Vec<u8>; AXES],
    ) -> Result<CycleHealth, BusError> {
        self.exchange_cycle(outputs, inputs)
            .map_err(BusError::Master)
    }

    fn timing(&self) -> Option<CycleTiming> {
        self.cycle_timing()
    }
}

impl EthercatBus {
    fn start_cycle(&mut self, d: &DriveDescription, period_s: f64) -> Result<(), String> {
        self.period_s = period_s;
        let transition = Duration::from_secs_f64(d.bus.transition_timeout_s);
        let (priority, cpus) = (d.bus.realtime_priority, d.bus.cpus.clone());
        let pdu = super::pdu_timeout(period_s);
        let md = open(&self.link, transition, pdu, priority, &cpus).map_err(|e| e.to_string())?;
        let shared = Arc::new(Shared {
            state: Mutex::new(State::default()),
            cv: Condvar::new(),
        });
        let (ready_tx, ready_rx) = std::sync::mpsc::channel();
        let (d2, s2) = (d.clone(), shared.clone());
        let thread = std::thread::Builder::new()
            .name("ethercat-cycle".into())
            .spawn(move || {
                let r = rt::apply_to_current_thread(priority, &cpus)
                    .and_then(|()| block_on(bring_up(&md, &d2, period_s, &s2, &ready_tx)));
                if let Err(e) = r {
                    let _ = ready_tx.send(Err(e.clone()));
                    if let Ok(mut st) = s2.state.lock() {
                        st.dead = Some(e);
                    }
                    s2.cv.notify_all();
                }
            })
            .map_err(|e| self.err(format!("cannot start the cycle thread: {e}")))?;
        self.thread = Some(thread);
        self.shared = Some(shared);
        // Bring-up is INIT, PRE-OP, SDOs, SAFE-OP, OP: four transitions plus DC settling.
        let wait = transition * 6 + Duration::from_secs(2);
        match ready_rx.recv_timeout(wait) {
            Ok(Ok(())) => Ok(()),
            Ok(Err(e)) => Err(self.err(e)),
            Err(_) => Err(self.err(format!(
                "bring-up did not finish in {:.1} s",
                wait.as_secs_f64()
            ))),
        }
    }

    fn exchange_cycle(
        &mut self,
        outputs: &[Vec<u8>; AXES],
        inputs: &mut [Vec<u8>; AXES],
    ) -> Result<CycleHealth, String> {
        let Some(shared) = self.shared.clone() else {
            return Err(self.err("the bus is not started".into()));
        };
        let timeout = Duration::from_secs_f64(3.0 * self.period_s) + Duration::from_millis(100);
        let mut st = shared
            .state
            .lock()
            .map_err(|_| self.err("poisoned".into()))?;
        st.outputs.clone_from(outputs);
        // Frames that took their outputs since the last return went out with the ones written
        // before: the control loop was late for them.
        let missed = st
            .returned_started
            .map_or(0, |r| st.started.saturating_sub(r));
        st.late_outputs += missed;
        st.missed += missed;
        // The next frame to start carries these outputs; its completion is frame `started + 1`.
        let ours = st.started + 1;
        let (mut st, t) = shared
            .cv
            .wait_timeout_while(st, timeout, |s| s.seq < ours && s.dead.is_none())
            .map_err(|_| self.err("poisoned".into()))?;
        if let Some(e) = &st.dead {
            return Err(self.err(format!("the cycle thread stopped: {e}")));
        }
        if t.timed_out() {
            return Err(self.err(format!(
                "no cycle completed in {:.0} ms",
                timeout.as_secs_f64() * 1e3
            )));
        }
        inputs.clone_from(&st.inputs);
        let health = CycleHealth {
            stale_feedback: st.stale,
            missed_deadline: st.late || missed > 0,
        };
        st.returned_started = Some(st.started);
        Ok(health)
    }

    fn cycle_timing(&self) -> Option<CycleTiming> {
        let s = self.shared.as_ref()?;
        let st = s.state.lock().ok()?;
        let (j, rt) = (sorted(&st.jitter_ns), sorted(&st.round_trip_ns));
        Some(CycleTiming {
            cycles: st.cycles,
            missed_deadlines: st.missed,
            working_counter_errors: st.wkc_errors,
            late_outputs: st.late_outputs,
            distributed_clocks: st.distributed_clocks,
            jitter_median_ns: pick(&j, 0.5),
            jitter_p99_ns: pick(&j, 0.99),
            jitter_max_ns: pick(&j, 1.0),
            round_trip_median_ns: pick(&rt, 0.5),
            round_trip_p99_ns: pick(&rt, 0.99),
            round_trip_max_ns: pick(&rt, 1.0),
        })
    }
}

fn sorted(v: &[f32]) -> Vec<f32> {
    let mut v = v.to_vec();
    v.sort_by(f32::total_cmp);
    v
}

/// The `q` quantile of sorted samples (0 when there are none).
fn pick(v: &[f32], q: f64) -> f64 {
    v.get(((v.len().max(1) - 1) as f64 * q).round() as usize)
        .map_or(0.0, |x| f64::from(*x))
}

type Group<S, DC> = SubDeviceGroup<MAX_SUBDEVICES, PDI_LEN, DefaultLock, S, DC>;

/// What one process-data exchange returned.
struct Exchanged {
    working_counter: u16,
    all_op: bool,
    /// With distributed clocks: when the next cycle should start, after this one's start, to
    /// stay locked to SYNC0.
    next_cycle_wait: Option<Duration>,
}

/// One process-data exchange, with or without distributed clocks.
trait Exchange {
    async fn exchange(
        &self,
        md: &MainDevice<'static>,
    ) -> Result<Exchanged, ethercrab::error::Error>;
}

impl Exchange for Group<Op, NoDc> {
    async fn exchange(
        &self,
        md: &MainDevice<'static>,
    ) -> Result<Exchanged, ethercrab::error::Error> {
        let r = self.tx_rx(md).await?;
        Ok(Exchanged {
            working_counter: r.working_counter,
            all_op: r.all_op(),
            next_cycle_wait: None,
        })
    }
}

impl Exchange for Group<Op, HasDc> {
    async fn exchange(
        &self,
        md: &MainDevice<'static>,
    ) -> Result<Exchanged, ethercrab::error::Error> {
        let r = self.tx_rx_dc(md).await?;
        Ok(Exchanged {
            working_counter: r.working_counter,
            all_op: r.all_op(),
            next_cycle_wait: Some(r.extra.next_cycle_wait),
        })
    }
}

/// A SubDevice as the bus reports it: name, vendor, product, whether it has distributed
/// clocks.
type Found = (String, u32, u32, bool);

/// Whether the bus is what the description says, drive by drive: as many SubDevices, and at
/// each slider's bus position the drive it names (a name or id of 0 or empty matches any).
fn check_identities(found: &[Found], d: &DriveDescription) -> Result<(), String> {
    let want = AXES + d.bus.other_subdevices;
    if found.len() != want {
        let names: Vec<String> = found.iter().map(|f| f.0.clone()).collect();
        return Err(format!(
            "found {} SubDevices ({}) but the drive description expects {AXES} drives and {} others",
            found.len(),
            names.join(", "),
            d.bus.other_subdevices
        ));
    }
    for i in 0..AXES {
        let e = d.axis(i);
        let Some((name, vendor, product, _)) = found.get(e.bus_position) else {
            return Err(format!(
                "slider {}: no SubDevice at bus position {}",
                e.slider, e.bus_position
            ));
        };
        let ok = (e.name.is_empty() || &e.name == name)
            && (e.vendor_id == 0 || e.vendor_id == *vendor)
            && (e.product_id == 0 || e.product_id == *product);
        if !ok {
            return Err(format!(
                "slider {}: bus position {} holds `{name}` (vendor {vendor:#x}, product \
                 {product:#x}) but the description expects `{}` (vendor {:#x}, product {:#x})",
                e.slider, e.bus_position, e.name, e.vendor_id, e.product_id
            ));
        }
    }
    Ok(())
}

async fn bring_up(
    md: &MainDevice<'static>,
    d: &DriveDescription,
    period_s: f64,
    shared: &Shared,
    ready: &std::sync::mpsc::Sender<Result<(), String>>,
) -> Result<(), String> {
    let mut group = md
        .init_single_group::<MAX_SUBDEVICES, PDI_LEN>(ethercrab::std::ethercat_now)
        .await
        .map_err(|e| format!("INIT -> PRE-OP: {e}"))?;
    // The bus must be what the description says, drive by drive.
    let found: Vec<Found> = group
        .iter(md)
        .map(|s| {
            let id = s.identity();
            (
                s.name().to_string(),
                id.vendor_id,
                id.product_id,
                s.dc_support().any(),
            )
        })
        .collect();
    check_identities(&found, d)?;
    // PRE-OP: PDO mapping and CSP over CoE.
    for i in 0..AXES {
        let e = d.axis(i);
        let sd = group
            .subdevice(md, e.bus_position)
            .map_err(|err| format!("slider {}: {err}", e.slider))?;
        for w in d.startup_sdos(i, period_s) {
            let r = match w.value.len() {
                1 => sd.sdo_write(w.index, w.sub, w.value[0]).await,
                2 => {
                    sd.sdo_write(w.index, w.sub, u16::from_le_bytes([w.value[0], w.value[1]]))
                        .await
                }
                _ => {
                    let b = [w.value[0], w.value[1], w.value[2], w.value[3]];
                    sd.sdo_write(w.index, w.sub, u32::from_le_bytes(b)).await
                }
            };
            if let Err(err) = r {
                let why = super::diagnose::mapping_refusal(&sd, &w).await;
                return Err(format!(
                    "slider {}: SDO write {:#06x}:{}: {err}{why}",
                    e.slider, w.index, w.sub
                ));
            }
        }
        // Some drives take a mapping write and keep what they can: read it back.
        super::diagnose::verify_mapping(&sd, &d.pdo)
            .await
            .map_err(|why| format!("slider {}: {why}", e.slider))?;
    }
    let addresses: Vec<u16> = group.iter(md).map(|s| s.configured_address()).collect();
    let dc = d.bus.distributed_clocks && (0..AXES).all(|i| found[d.axis(i).bus_position].3);
    if dc {
        let positions: Vec<usize> = (0..AXES).map(|i| d.axis(i).bus_position).collect();
        for (k, mut sd) in group.iter_mut(md).enumerate() {
            if positions.contains(&k) {
                sd.set_dc_sync(DcSync::Sync0);
            }
        }
    }
    let group = group
        .into_pre_op_pdi(md)
        .await
        .map_err(|e| format!("PRE-OP (PDI): {e}"))?;
    let run = Bringup {
        md,
        d,
        period_s,
        shared,
        ready,
        addresses: &addresses,
    };
    if dc {
        let period = Duration::from_secs_f64(period_s);
        let group = group
            .configure_dc_sync(
                md,
                DcConfiguration {
                    start_delay: Duration::from_millis(100),
                    sync0_period: period,
                    // Frames go out half a period before SYNC0 latches them.
                    sync0_shift: period / 2,
                },
            )
            .await
            .map_err(|e| format!("distributed clocks: {e}"))?;
        run.run_in_op(group).await
    } else {
        run.run_in_op(group).await
    }
}

/// What the bring-up's last steps and the cycle need, whichever clocks the group runs on.
struct Bringup<'a> {
    md: &'a MainDevice<'static>,
    d: &'a DriveDescription,
    period_s: f64,
    shared: &'a Shared,
    ready: &'a std::sync::mpsc::Sender<Result<(), String>>,
    addresses: &'a [u16],
}

impl Bringup<'_> {
    /// PRE-OP -> SAFE-OP -> OP, naming a drive that refuses, then the cycle until stopped.
    async fn run_in_op<DC>(&self, group: Group<PreOpPdi, DC>) -> Result<(), String>
    where
        Group<Op, DC>: Exchange,
    {
        let (md, d, addresses) = (self.md, self.d, self.addresses);
        let group = match group.into_safe_op(md).await {
            Ok(g) => g,
            Err(e) => return Err(refused(md, d, addresses, "PRE-OP -> SAFE-OP", e).await),
        };
        let group = match group.request_into_op(md).await {
            Ok(g) => g,
            Err(e) => return Err(refused(md, d, addresses, "SAFE-OP -> OP", e).await),
        };
        cycle(
            md,
            group,
            d,
            self.period_s,
            self.shared,
            self.ready,
            addresses,
        )
        .await
    }
}

async fn refused(
    md: &MainDevice<'static>,
    d: &DriveDescription,
    addresses: &[u16],
    step: &str,
    e: ethercrab::error::Error,
) -> String {
    let report = super::diagnose::al_report(md, d, addresses).await;
    format!("{step}: {e}: {report}")
}

/// Sleeps until `t`: coarse sleep, then a spin for the last 200 us.
fn sleep_until(t: Instant) {
    let now = Instant::now();
    if t > now + Duration::from_micros(200) {
        std::thread::sleep(t - now - Duration::from_micros(200));
    }
    while Instant::now() < t {
        std::hint::spin_loop();
    }
}

async fn cycle<DC>(
    md: &MainDevice<'static>,
    group: Group<Op, DC>,
    d: &DriveDescription,
    period_s: f64,
    shared: &Shared,
    ready: &std::sync::mpsc::Sender<Result<(), String>>,
    addresses: &[u16],
) -> Result<(), String>
where
    Group<Op, DC>: Exchange,
{
    let period = Duration::from_secs_f64(period_s);
    let (rx_len, tx_len) = (d.pdo.rx_len(), d.pdo.tx_len());
    for i in 0..AXES {
        let e = d.axis(i);
        let sd = group
            .subdevice(md, e.bus_position)
            .map_err(|x| x.to_string())?;
        let io = sd.io_raw();
        if io.outputs().len() != rx_len || io.inputs().len() != tx_len {
            return Err(format!(
                "slider {}: the drive maps {} output and {} input bytes, the description {} and {}",
                e.slider,
                io.outputs().len(),
                io.inputs().len(),
                rx_len,
                tx_len
            ));
        }
    }
    // The LRW's working counter when every SubDevice took part: +2 for each that writes
    // outputs, +1 for each that reads inputs. Anything else means a SubDevice missed the frame
    // (lost, or out of OP), so its inputs are stale.
    let expected_wkc: u16 = group
        .iter(md)
        .map(|sd| {
            let io = sd.io_raw();
            2 * u16::from(!io.outputs().is_empty()) + u16::from(!io.inputs().is_empty())
        })
        .sum();
    // SAFE-OP -> OP completes while process data flows.
    let deadline = Instant::now() + Duration::from_secs_f64(d.bus.transition_timeout_s);
    loop {
        let t = Instant::now();
        let r = group
            .exchange(md)
            .await
            .map_err(|e| format!("SAFE-OP -> OP: {e}"))?;
        if r.all_op {
            break;
        }
        if t > deadline {
            let report = super::diagnose::al_report(md, d, addresses).await;
            return Err(format!(
                "SAFE-OP -> OP: not all SubDevices in OP after {} s: {report}",
                d.bus.transition_timeout_s
            ));
        }
        sleep_until(t + r.next_cycle_wait.unwrap_or(period));
    }
    {
        let mut st = shared.state.lock().map_err(|_| "poisoned".to_string())?;
        st.outputs = std::array::from_fn(|_| vec![0; rx_len]);
        st.inputs = std::array::from_fn(|_| vec![0; tx_len]);
    }
    let _ = ready.send(Ok(()));
    // Without distributed clocks the schedule is t0 + k T on the host clock; with them each
    // cycle starts where the last exchange said, which keeps the frames at the SYNC0 shift.
    let t0 = Instant::now();
    let mut k: u32 = 0;
    let mut next_dc: Option<Instant> = None;

    loop {
        k += 1;
        let scheduled = next_dc.unwrap_or(t0 + period * k);
        sleep_until(scheduled);
        let started = Instant::now();
        let late_ns = started.duration_since(scheduled).as_nanos() as f64;
        let late = late_ns > period.as_nanos() as f64;
        if late {
            // Re-anchor on the schedule instead of bursting to catch up.
            k += (late_ns / period.as_nanos() as f64) as u32;
        }
        {
            let mut st = shared.state.lock().map_err(|_| "poisoned".to_string())?;
            if st.stop {
                break;
            }
            st.started += 1;
            for i in 0..AXES {
                let sd = group
                    .subdevice(md, d.axis(i).bus_position)
                    .map_err(|x| x.to_string())?;
                sd.outputs_raw_mut().copy_from_slice(&st.outputs[i]);
            }
        }
        let sent = Instant::now();
        let r = group.exchange(md).await;
        let round_trip_ns = sent.elapsed().as_nanos() as f32;
        let wkc_ok = r.as_ref().is_ok_and(|x| x.working_counter == expected_wkc);
        next_dc = r
            .as_ref()
            .ok()
            .and_then(|x| x.next_cycle_wait)
            .map(|w| started + w);
        let mut st = shared.state.lock().map_err(|_| "poisoned".to_string())?;
        st.distributed_clocks = next_dc.is_some() || st.distributed_clocks;
        st.stale = !wkc_ok;
        st.wkc_errors += u64::from(r.is_ok() && !wkc_ok);
        if wkc_ok {
            for i in 0..AXES {
                let sd = group
                    .subdevice(md, d.axis(i).bus_position)
                    .map_err(|x| x.to_string())?;
                st.inputs[i].copy_from_slice(&sd.inputs_raw());
            }
        }
        st.late = late;
        st.cycles += 1;
        st.missed += u64::from(late);
        if st.jitter_ns.len() < MAX_JITTER_SAMPLES {
            st.jitter_ns.push(late_ns as f32);
            st.round_trip_ns.push(round_trip_ns);
        }
        st.seq += 1;
        drop(st);
        shared.cv.notify_all();
    }
    // Back to INIT, best effort: the drives are already disabled by the backend.
    if let Ok(g) = group.into_safe_op(md).await {
        if let Ok(g) = g.into_pre_op(md).await {
            let _ = g.into_init(md).await;
        }
    }
    Ok(())
}
