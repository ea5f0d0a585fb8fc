//! Parameters of the IEA 15 MW turbine on its monopile, each with its source. Files named here are the
//! IEA-15-240-RWT repository's (commit 6b3fd8ac, Apache-2.0; copies and provenance in
//! `../shared/reference/iea15mw/README.md`). Values marked *assumed* are not in the reference data.

// Every value keeps the digits of its source file (SubDyn, ElastoDyn, HydroDyn), beyond f64's.
#![allow(clippy::excessive_precision)]
/// Water depth = mudline below MSL \[m\]: SubDyn joint 1 at Z = −30 m, clamped (all six `RctTD*`/`RctRD*` = 1)
/// (`IEA-15-240-RWT-Monopile_SubDyn.dat`).
pub const WATER_DEPTH: f64 = 30.0;
/// Top of the monopile / transition piece = tower base above MSL \[m\] (`TowerBsHt`, ElastoDyn; SubDyn joint 19).
pub const TOWER_BASE_HEIGHT: f64 = 15.0;
/// Tower top above MSL \[m\] (`TowerHt`, `IEA-15-240-RWT-Monopile_ElastoDyn.dat`).
pub const TOWER_TOP_HEIGHT: f64 = 144.386;
/// Monopile outer diameter \[m\] (`XsecD` of every SubDyn property set).
pub const MONOPILE_DIAMETER: f64 = 10.0;
/// Monopile wall thickness of the nine 5 m segments from the mudline up (−30…15 m) \[m\] (`XsecT` of SubDyn
/// property sets 1–9).
pub const MONOPILE_THICKNESS: [f64; 9] =
    [0.055341, 0.053449, 0.051509, 0.049527, 0.047517, 0.045517, 0.043527, 0.042242, 0.041058];
/// Length of one monopile property segment \[m\] (SubDyn joints every 5 m).
pub const MONOPILE_SEGMENT: f64 = 5.0;
/// Steel Young's modulus \[Pa\] (`YoungE`, SubDyn).
pub const STEEL_E: f64 = 2.0e11;
/// Steel density [kg/m³] (`MatDens`, SubDyn).
pub const STEEL_DENSITY: f64 = 7800.0;
/// Transition-piece mass at the top of the monopile \[kg\] and its rotary inertia about a horizontal axis
/// [kg m²] (SubDyn concentrated mass at joint 19: `JMass`, `JMXX` = `JMYY`).
pub const TRANSITION_PIECE_MASS: f64 = 100_000.0;
/// See [`TRANSITION_PIECE_MASS`].
pub const TRANSITION_PIECE_INERTIA: f64 = 1_250_000.0;

/// Distributed tower properties `[HtFract, TMassDen (kg/m), TwFAStif (N m²)]` from the tower base to the top
/// (`IEA-15-240-RWT-Monopile_ElastoDyn_tower.dat`; `TwSSStif` equals `TwFAStif`; all adjustment factors 1).
pub const TOWER_STATIONS: [[f64; 3]; 20] = [
    [0.000000000000000, 10314.84441173360, 3.065446681730710e12],
    [0.1004745490238510, 10314.84441173360, 3.065446681730710e12],
    [0.1004822778353140, 9523.818531177400, 2.832084716093430e12],
    [0.2009490980477020, 9453.084405718950, 2.769450452002750e12],
    [0.2009568268591660, 8761.306059261840, 2.568166429175230e12],
    [0.3014236470715530, 8333.524388530640, 2.210055981076240e12],
    [0.3014313758830170, 7943.339505959190, 2.107286870484590e12],
    [0.4018981960954040, 7428.459476674180, 1.723500010954970e12],
    [0.4019059249068680, 7087.214160266680, 1.644879215976750e12],
    [0.5023727451192560, 6538.098082624470, 1.291405296742770e12],
    [0.5023804739307190, 6197.174861548130, 1.224548874057190e12],
    [0.6028472941431070, 5616.516314866140, 9.115849751112290e11],
    [0.6028550229545700, 5253.477923437150, 8.530980440238870e11],
    [0.7033218431669580, 4910.275969995680, 6.965892589608760e11],
    [0.7033295719784210, 4334.167603205980, 6.154309947959970e11],
    [0.8037963921908090, 4232.816565257490, 5.732589718113060e11],
    [0.8038041210022720, 3673.387789838780, 4.979639354642210e11],
    [0.9042709412146600, 3577.282612388080, 4.598937820986930e11],
    [0.9042786700261230, 4120.141253172980, 5.291723868157960e11],
    [1.000000000000000, 4074.837331422720, 5.119078821628500e11],
];

/// Tower outer diameter `[HtFract, D (m)]` (`tower.outer_shape_bem.outer_diameter`, `IEA-15-240-RWT.yaml`),
/// for the wind drag.
pub const TOWER_DIAMETER: [[f64; 2]; 10] = [
    [0.0, 10.000],
    [0.10047, 10.000],
    [0.20095, 9.926],
    [0.30142, 9.443],
    [0.40190, 8.833],
    [0.50237, 8.151],
    [0.60285, 7.390],
    [0.70332, 6.909],
    [0.80380, 6.748],
    [1.0, 6.500],
];
/// Drag coefficient of the tower and monopile [-] (`drag_coefficient`, `IEA-15-240-RWT.yaml`).
pub const TOWER_DRAG_COEFFICIENT: f64 = 0.5;

/// Nacelle mass \[kg\] (`NacMass`, ElastoDyn) and its centre of mass from the tower top, downwind and up \[m\]
/// (`NacCMxn` = −5.125, `NacCMzn` = 4.315).
pub const NACELLE_MASS: f64 = 644_857.0;
/// See [`NACELLE_MASS`].
pub const NACELLE_CM: [f64; 2] = [-5.125, 4.315];
/// Yaw-bearing mass at the tower top \[kg\] (`YawBrMass`, ElastoDyn).
pub const YAW_BEARING_MASS: f64 = 28_249.0;
/// Hub mass \[kg\] (`HubMass`) and hub inertia about the rotor axis [kg m²] (`HubIner`, ElastoDyn).
pub const HUB_MASS: f64 = 69_131.0;
/// See [`HUB_MASS`].
pub const HUB_INERTIA: f64 = 969_952.0;
/// Rotor apex (hub centre) from the tower top, downwind and up \[m\]: `overhang` 12.0313 m upwind and
/// `distance_tt_hub` 5.614 m (`IEA-15-240-RWT.yaml`, nacelle drivetrain); 144.386 + 5.614 = 150.0 m, the
/// study's hub height (MODEL.md §2).
pub const HUB_OFFSET: [f64; 2] = [-12.0313, 5.614];
/// Hub radius: rotor apex to blade root \[m\] (`HubRad`, ElastoDyn) and hub diameter 7.94 m (`hub.diameter`, yaml).
pub const HUB_RADIUS: f64 = 3.97;
/// Mass of one blade \[kg\] and its centre of mass from the root \[m\]: `BMassDen` of
/// `IEA-15-240-RWT_ElastoDyn_blade.dat` integrated over 117 m (68.5 t, CoG 27.5 m; reference README).
pub const BLADE_MASS: f64 = 68_500.0;
/// See [`BLADE_MASS`].
pub const BLADE_CM_FROM_ROOT: f64 = 27.5;
/// Planform area of one blade ∫c dr \[m²\] (`BlChord` of `IEA-15-240-RWT_AeroDyn15_blade.dat`, trapezoidal
/// over its 50 stations: 476.5 m²).
pub const BLADE_PLANFORM_AREA: f64 = 476.5;
/// Drag coefficient of a parked, feathered blade on its planform area [-]. *Assumed*: feathered, the wind
/// meets the blades near zero angle of attack (profile C_d ≈ 0.01 outboard) but the cylindrical root
/// (C_d 0.35–0.5 in the polars) and the twist raise the average; 0.1 is taken.
pub const BLADE_FEATHERED_DRAG_COEFFICIENT: f64 = 0.1;
/// Frontal area \[m²\] and drag coefficient [-] of nacelle and hub together. *Assumed*: the reference data give
/// no nacelle outer shape; a bluff body of about 10 m × 10 m with C_d = 1.0.
pub const NACELLE_FRONTAL_AREA: f64 = 100.0;
/// See [`NACELLE_FRONTAL_AREA`].
pub const NACELLE_DRAG_COEFFICIENT: f64 = 1.0;

/// Water density [kg/m³] (HydroDyn `WtrDens` "default" = OpenFAST's 1025).
pub const WATER_DENSITY: f64 = 1025.0;
/// Morison added-mass and drag coefficients of the monopile [-] (HydroDyn `SimplCa` = 1, `SimplCd` = 1).
pub const MORISON_CA: f64 = 1.0;
/// See [`MORISON_CA`].
pub const MORISON_CD: f64 = 1.0;
/// The monopile is flooded up to MSL (HydroDyn filled group, `FillFSLoc` = 0, `FillDens` default).
pub const FILL_LEVEL: f64 = 0.0;
/// Air density [kg/m³] (the yaml's `environment.air_density`).
pub const AIR_DENSITY: f64 = 1.225;
/// Gravity [m/s²] (OpenFAST's default).
pub const GRAVITY: f64 = 9.80665;

/// Finite elements of the monopile (−30…15 m) and of the tower (15…144.386 m) [-]: 2.5 m and ≈ 3.2 m
/// elements; the first frequency changes by < 0.01 % when both are doubled (see the structure tests).
pub const MONOPILE_ELEMENTS: usize = 18;
/// See [`MONOPILE_ELEMENTS`].
pub const TOWER_ELEMENTS: usize = 40;
