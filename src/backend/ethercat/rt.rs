//! Real-time scheduling of the EtherCAT threads: a SCHED_FIFO priority and CPU pinning, from
//! the drive description's `[bus]` section, applied by each thread to itself.
//!
//! A jitter of a few tens of microseconds needs both on a general-purpose kernel (better on
//! PREEMPT_RT): without a real-time priority the cycle thread queues behind any busy process,
//! and without pinning it migrates between cores and loses its cache.

/// Applies `priority` (0 = leave the scheduler alone, else SCHED_FIFO 1-99) and `cpus` (empty =
/// any) to the calling thread. The error says what was refused and what grants it.
pub fn apply_to_current_thread(priority: u8, cpus: &[usize]) -> Result<(), String> {
    imp::pin(cpus)?;
    imp::priority(priority)
}

#[cfg(target_os = "linux")]
mod imp {
    pub fn pin(cpus: &[usize]) -> Result<(), String> {
        if cpus.is_empty() {
            return Ok(());
        }
        // SAFETY: a zeroed cpu_set_t is the empty set; CPU_SET writes within it for indices
        // below CPU_SETSIZE, which is checked first.
        unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            for &c in cpus {
                if c >= libc::CPU_SETSIZE as usize {
                    return Err(format!(
                        "bus.cpus: CPU {c} is beyond the {} the kernel can name",
                        libc::CPU_SETSIZE
                    ));
                }
                libc::CPU_SET(c, &mut set);
            }
            if libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) != 0 {
                return Err(format!(
                    "bus.cpus: cannot pin the EtherCAT thread to CPUs {cpus:?}: {} (is every CPU online? `nproc --all`)",
                    std::io::Error::last_os_error()
                ));
            }
        }
        Ok(())
    }

    pub fn priority(priority: u8) -> Result<(), String> {
        if priority == 0 {
            return Ok(());
        }
        let param = libc::sched_param {
            sched_priority: i32::from(priority),
        };
        // SAFETY: plain syscall on the calling thread (pid 0) with a valid parameter struct.
        if unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) } != 0 {
            return Err(format!(
                "bus.realtime_priority: cannot run the EtherCAT thread at SCHED_FIFO priority {priority}: {} (needs root, CAP_SYS_NICE, or `rtprio {priority}` in /etc/security/limits.conf; 0 runs without)",
                std::io::Error::last_os_error()
            ));
        }
        Ok(())
    }

    /// The CPUs the calling thread may run on.
    #[cfg(test)]
    pub fn affinity() -> Vec<usize> {
        // SAFETY: sched_getaffinity fills the zeroed set; CPU_ISSET reads within it.
        unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set);
            (0..libc::CPU_SETSIZE as usize)
                .filter(|&c| libc::CPU_ISSET(c, &set))
                .collect()
        }
    }
}

#[cfg(not(target_os = "linux"))]
mod imp {
    pub fn pin(cpus: &[usize]) -> Result<(), String> {
        if cpus.is_empty() {
            Ok(())
        } else {
            Err("bus.cpus: CPU pinning is implemented for Linux only".into())
        }
    }

    pub fn priority(priority: u8) -> Result<(), String> {
        if priority == 0 {
            Ok(())
        } else {
            Err("bus.realtime_priority: real-time scheduling is implemented for Linux only".into())
        }
    }
}

#[cfg(all(test, target_os = "linux"))]
mod tests {
    use super::*;

    #[test]
    fn pinning_restricts_the_thread_to_the_cpus_given() {
        std::thread::spawn(|| {
            let before = imp::affinity();
            let cpu = before[0];
            apply_to_current_thread(0, &[cpu]).unwrap();
            assert_eq!(imp::affinity(), vec![cpu]);
        })
        .join()
        .unwrap();
    }

    #[test]
    fn refusals_name_the_field() {
        let e = apply_to_current_thread(0, &[1 << 20]).unwrap_err();
        assert!(e.starts_with("bus.cpus"), "{e}");
        // Defaults leave the thread alone.
        apply_to_current_thread(0, &[]).unwrap();
    }
}
