//! The simulation parameters a user may set, defined once: the same struct is the command-line
//! flags of `simulate` and `render` (`#[command(flatten)]`) and a scene file's `[params]` table
//! (`serde`). Clap checks the ranges it can (K, passes, the heuristic sequence, wind as X,Y,Z);
//! [`SimParams::validate`] checks the rest (dt, gravity, finiteness) for both.

use loam_core::params::MAX_PASSES;
use loam_core::{Heuristic, Model, Reach, SimParams};
use serde::Deserialize;

/// Simulation parameters from flags or a scene's `[params]`; unset ones keep their value.
#[derive(Clone, Debug, Default, PartialEq, clap::Args, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParamArgs {
    /// Time step in seconds [default 1/60, or the scene's].
    #[arg(long, allow_negative_numbers = true)]
    pub dt: Option<f32>,
    /// Gravity in voxels/s^2 along -y [default 9.81, or the scene's].
    #[arg(long, allow_negative_numbers = true)]
    pub gravity: Option<f32>,
    /// Neighbourhood size K, 1..=16: speeds are held to K/dt [default 1].
    #[arg(long, value_parser = parse_k)]
    pub k: Option<u32>,
    /// Overflow heuristic 1..4, or a per-pass sequence such as 2,1,2,1 [default 1].
    #[arg(long, value_parser = parse_heuristics, value_name = "H[,H...]")]
    pub heuristic: Option<Heuristics>,
    /// Overflow passes per step, 0..=64 [default 4].
    #[arg(long, value_parser = clap::value_parser!(u32).range(0..=MAX_PASSES as i64))]
    pub passes: Option<u32>,
    /// Wind acceleration X,Y,Z in voxels/s^2 [default 0,0,0].
    #[arg(long, allow_negative_numbers = true, value_parser = parse_wind, value_name = "X,Y,Z")]
    pub wind: Option<[f32; 3]>,
    /// The rules: seed (the thesis's, exactly) or sand (slopes that fail at the angle of
    /// repose, sand at rest still) [default sand].
    #[arg(long, value_parser = parse_model, value_name = "seed|sand")]
    pub model: Option<ModelName>,
    /// The sand model's angle of repose in degrees, 10..=60 [default 33].
    #[arg(long, value_parser = parse_repose, value_name = "DEG")]
    pub repose: Option<f32>,
    /// Flow with inertia in the sand model: a column slumps and spreads instead of eroding from
    /// its top (`--flow`, or `--flow false`) [default off].
    #[arg(long, num_args = 0..=1, default_missing_value = "true", value_name = "BOOL")]
    pub flow: Option<bool>,
}

/// Parses an angle of repose for clap: a number of degrees that [`SimParams::validate`] accepts.
pub fn parse_repose(text: &str) -> Result<f32, String> {
    let deg: f32 = text.trim().parse().map_err(|_| format!("angle of repose '{text}' is not a number"))?;
    let params = SimParams { repose: deg, ..Default::default() };
    params.validate().map(|_| deg).map_err(|e| e.to_string())
}

/// A model by name (`seed` or `sand`), for flags and a scene's `model = "sand"`.
#[derive(Copy, Clone, Debug, PartialEq, Deserialize)]
#[serde(try_from = "String")]
pub struct ModelName(pub Model);

impl TryFrom<String> for ModelName {
    type Error = loam_core::Error;

    fn try_from(text: String) -> Result<Self, Self::Error> {
        Model::parse(&text).map(Self)
    }
}

/// Parses a model name for clap.
pub fn parse_model(text: &str) -> Result<ModelName, String> {
    Model::parse(text).map(ModelName).map_err(|e| e.to_string())
}

/// A heuristic per overflow pass, cycled: `"2"` or `"2,1,2,1"` (a scene may also write `2`).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(try_from = "HeuristicText")]
pub struct Heuristics(pub Vec<Heuristic>);

/// A scene's `heuristic`: a string or a bare number.
#[derive(Deserialize)]
#[serde(untagged)]
enum HeuristicText {
    Text(String),
    Number(u32),
}

impl TryFrom<HeuristicText> for Heuristics {
    type Error = loam_core::Error;

    fn try_from(h: HeuristicText) -> Result<Self, Self::Error> {
        match h {
            HeuristicText::Text(t) => Heuristic::parse_sequence(&t).map(Self),
            HeuristicText::Number(n) => Heuristic::from_number(n).map(|h| Self(vec![h])),
        }
    }
}

/// Parses K for clap: a whole number that [`Reach::new`] accepts.
pub fn parse_k(text: &str) -> Result<u32, String> {
    let k: u32 = text.trim().parse().map_err(|_| format!("K = {text} is not a whole number"))?;
    Reach::new(k).map(Reach::get).map_err(|e| e.to_string())
}

/// Parses a heuristic or per-pass sequence for clap.
pub fn parse_heuristics(text: &str) -> Result<Heuristics, String> {
    Heuristic::parse_sequence(text).map(Heuristics).map_err(|e| e.to_string())
}

/// Parses "X,Y,Z" into three finite numbers.
pub fn parse_wind(text: &str) -> Result<[f32; 3], String> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(format!("'{text}' must be three numbers X,Y,Z"));
    }
    let mut out = [0f32; 3];
    for (o, p) in out.iter_mut().zip(&parts) {
        *o = p.parse().map_err(|_| format!("'{p}' is not a number"))?;
        if !o.is_finite() {
            return Err(format!("'{p}' is not finite"));
        }
    }
    Ok(out)
}

impl ParamArgs {
    /// Applies the set fields to `params` and validates the result.
    pub fn apply(&self, params: &mut SimParams) -> Result<(), loam_core::Error> {
        if let Some(v) = self.dt {
            params.dt = v;
        }
        if let Some(v) = self.gravity {
            params.gravity = v;
        }
        if let Some(v) = self.k {
            params.k = Reach::new(v)?;
        }
        if let Some(v) = &self.heuristic {
            params.heuristics = v.0.clone();
        }
        if let Some(v) = self.passes {
            params.passes = v;
        }
        if let Some(v) = self.wind {
            params.wind = v;
        }
        if let Some(v) = self.model {
            params.model = v.0;
        }
        if let Some(v) = self.repose {
            params.repose = v;
        }
        if let Some(v) = self.flow {
            params.flow = v;
        }
        params.validate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Debug, Parser)]
    struct Cli {
        #[command(flatten)]
        p: ParamArgs,
    }

    #[test]
    fn flags_and_scene_tables_read_the_same_parameters() {
        let cli = Cli::try_parse_from(["t", "--k", "2", "--heuristic", "2,1", "--passes", "8", "--wind", "1,0,-2", "--dt", "0.01", "--model", "sand", "--repose", "40", "--flow"]).unwrap();
        let toml: ParamArgs =
            toml::from_str("k = 2\nheuristic = \"2,1\"\npasses = 8\nwind = [1.0, 0.0, -2.0]\ndt = 0.01\nmodel = \"sand\"\nrepose = 40\nflow = true").unwrap();
        assert_eq!(cli.p, toml);
        let bare: ParamArgs = toml::from_str("heuristic = 3").unwrap();
        assert_eq!(bare.heuristic, Some(Heuristics(vec![Heuristic::SpreadAbove])));
        let mut p = SimParams::default();
        cli.p.apply(&mut p).unwrap();
        assert_eq!((p.k.get(), p.passes, p.wind, p.heuristics.len(), p.model, p.repose, p.flow), (2, 8, [1.0, 0.0, -2.0], 2, Model::Sand, 40.0, true));
        // Flow is the sand model's: with the seed's rules it is refused, in one line.
        let seed = Cli::try_parse_from(["t", "--model", "seed", "--flow"]).unwrap();
        let e = seed.p.apply(&mut SimParams::default()).unwrap_err().to_string();
        assert!(e.contains("flow needs the sand model") && !e.contains('\n'), "{e}");
        let off = Cli::try_parse_from(["t", "--flow", "false"]).unwrap();
        assert_eq!(off.p.flow, Some(false));
    }

    #[test]
    fn clap_checks_ranges_with_the_value_in_the_message() {
        for (args, expect) in [
            (vec!["--k", "17"], "K = 17"),
            (vec!["--k", "0"], "K = 0"),
            (vec!["--passes", "65"], "65"),
            (vec!["--heuristic", "5"], "heuristic 5"),
            (vec!["--heuristic", "2,x"], "heuristic 'x'"),
            (vec!["--wind", "1,2"], "three numbers"),
            (vec!["--wind", "1,inf,2"], "not finite"),
            (vec!["--model", "clay"], "model 'clay'"),
            (vec!["--repose", "0"], "from 10 to 60°"),
            (vec!["--repose", "95"], "from 10 to 60°"),
        ] {
            let e = Cli::try_parse_from(std::iter::once("t").chain(args.iter().copied())).unwrap_err().to_string();
            assert!(e.lines().next().unwrap().contains(expect), "{args:?}: {e}");
        }
        let e = toml::from_str::<ParamArgs>("heuristic = \"9\"").unwrap_err();
        assert!(e.message().contains("heuristic 9"), "{}", e.message());
    }
}
