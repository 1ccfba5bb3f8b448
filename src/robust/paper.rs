//! The paper's published numbers for Section 4.2, kept as reference data.
//!
//! Everything here is copied from Chang et al. (2006): the constants of Section 4.2, Table 1
//! (`m_H` = 250 kg), Table 2 and the damping-ratio example in the text after Table 2. Nothing
//! here is computed; [`super::analysis`] computes the corresponding values from the model.

/// Servo constant `K_c` \[N/V\] (Section 4.2, after Eq. 30).
pub const K_C: f64 = 0.0529;
/// Servo constant `K_n` \[V s/m\] (Section 4.2, after Eq. 30).
pub const K_N: f64 = 0.002_425_52;
/// Lower mass bound `m_L` \[kg\] (after Eq. 33).
pub const M_LOW_KG: f64 = 50.0;
/// Upper mass bound `m_H` \[kg\] (after Eq. 33; Table 1 uses it).
pub const M_HIGH_KG: f64 = 250.0;
/// Lower damping bound `c_L` \[kg/s\] (after Eq. 33).
pub const C_LOW_KG_PER_S: f64 = 5.0;
/// Upper damping bound `c_H` \[kg/s\] (after Eq. 33).
pub const C_HIGH_KG_PER_S: f64 = 15.0;

/// Proportional gains `K_a` \[V/m\] of Tables 1 and 2.
pub const GAINS_KA: [f64; 5] = [0.1, 1.0, 5.0, 10.0, 12.0];

/// Table 1, row 1: `||G1(jw)||_inf` per gain of [`GAINS_KA`].
pub const HINF_NORM: [f64; 5] = [88.939455, 18.651650, 3.910155, 2.323414, 2.168739];

/// Table 1, row 2: `sup_w mu_Delta(G1(jw))` per gain of [`GAINS_KA`].
pub const SUP_MU: [f64; 5] = [0.666652, 0.666658, 0.752879, 0.929482, 0.989907];

/// Table 1, row 3: "Bandwidth (rad)" per gain of [`GAINS_KA`] \[rad/s\].
pub const BANDWIDTH_RAD_S: [f64; 5] = [0.00594, 0.0188, 0.0420, 0.0594, 0.0651];

/// Table 2: critical upper mass bound `m_H` \[kg\] per gain of [`GAINS_KA`].
pub const CRITICAL_M_HIGH_KG: [f64; 5] = [10400.0, 1414.9, 433.6, 281.8, 254.1];

/// Text after Table 2: "if the damping ratio is set to 0.707 ...".
pub const EXAMPLE_DAMPING_RATIO: f64 = 0.707;
/// "... then the proportional gain must be adjusted to 6.3" \[V/m\].
pub const EXAMPLE_KA: f64 = 6.3;
/// "... and the maximum structured singular value is then calculated as 0.801358".
pub const EXAMPLE_SUP_MU: f64 = 0.801358;
