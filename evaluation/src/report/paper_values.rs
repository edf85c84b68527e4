//! The paper's published numbers (Qureshi et al., Tables 1-3 and Figure 5),
//! printed beside ours. Percentages as the paper gives them.

/// Table 1: all, handshake, eye contact, smile (%, reordered to our event order after "all").
pub const PNET_ACCURACY: [f64; 4] = [88.9, 97.9, 92.3, 91.9];

/// Table 2 columns, in the order the report prints them.
pub const F1_COLUMNS: [(&str, &str); 7] = [
    ("qnet_d", "G-D"),
    ("qnet_d", "G"),
    ("qnet_d", "D"),
    ("qnet_im", "G-D"),
    ("qnet_im", "G"),
    ("qnet_im", "D"),
    ("random", "random"),
];

/// Table 2, rows overall, W, LTH, H, HS; columns as [`F1_COLUMNS`].
pub const F1: [[f64; 7]; 5] = [
    [0.949, 0.691, 0.682, 0.968, 0.934, 0.914, 0.238],
    [0.921, 0.517, 0.454, 0.925, 0.905, 0.781, 0.160],
    [0.972, 0.541, 0.635, 0.994, 0.993, 0.930, 0.222],
    [0.812, 0.478, 0.348, 0.967, 0.906, 0.935, 0.186],
    [0.967, 0.106, 0.781, 0.968, 0.923, 0.946, 0.328],
];

/// Table 2's last row: handshake ratio of Qnet_d, Qnet_im and random (live, section 5.2).
pub const HANDSHAKE_RATIO: [(&str, f64); 3] = [("qnet_d", 0.481), ("qnet_im", 0.514), ("random", 0.170)];

/// Table 3 (%), rows overall, W, LTH, H, HS; columns TPR, TNR, FPR, FNR, Acc.
pub const CONFUSION_QNET_D: [[f64; 5]; 5] = [
    [94.8, 98.3, 1.70, 5.12, 97.4],
    [100.0, 98.7, 1.30, 0.00, 98.8],
    [96.9, 99.4, 0.56, 3.15, 98.9],
    [69.2, 99.8, 0.17, 30.8, 96.2],
    [98.5, 91.3, 8.73, 1.46, 95.8],
];
pub const CONFUSION_QNET_IM: [[f64; 5]; 5] = [
    [96.8, 98.9, 1.07, 3.21, 98.4],
    [86.0, 100.0, 0.00, 14.0, 97.5],
    [99.4, 99.8, 0.25, 0.63, 99.6],
    [96.1, 99.6, 0.41, 3.95, 99.1],
    [100.0, 95.5, 4.49, 0.00, 97.3],
];

/// Figure 5: total reward over 600 live steps, trained Qnet and random.
pub const LIVE_REWARD: [(&str, f64); 2] = [("qnet_im", 66.0), ("random", 17.0)];
pub const LIVE_STEPS: usize = 600;
