//! Relative paths in a config file resolve against the file's directory.
//!
//! Every path key — `survey.point_clouds` and `survey.dem` (paths and globs),
//! `centerline.path`, `sections.reference`, `track.sections`,
//! `synth.sections`, `synth.out_dir`, `project.out_dir` and every
//! `routes[k].sections` (`--set routes.NAME.sections=…`) — that is relative,
//! whether the file states it or takes its default, is joined to the
//! directory of the config file, so `evroute run --config ~/road/my.toml`
//! reads and writes the same files from any working directory. A value given
//! with `--set` is typed at the command line and resolves against the
//! working directory, as any other command-line path does. Absolute paths and
//! empty ones (`sections.reference = ""`: no reference) are kept as they are;
//! [`Config::load`] makes the others absolute, so the config the optimizer
//! writes back (out/design.toml) names the same files wherever it is read.

use std::path::{Path, PathBuf};

use super::Config;

/// Every path key, in the dotted form `--set` and error messages use.
pub const PATH_KEYS: &[&str] = &[
    "survey.point_clouds",
    "survey.dem",
    "centerline.path",
    "sections.reference",
    "track.sections",
    "synth.sections",
    "synth.out_dir",
    "project.out_dir",
];

/// `base.join(p)` for a relative, non-empty `p`.
fn join(base: &Path, p: &Path) -> PathBuf {
    if p.as_os_str().is_empty() || p.is_absolute() {
        p.to_path_buf()
    } else {
        base.join(p)
    }
}

impl Config {
    /// Resolves every relative path key not in `skip` against `base` (the
    /// config file's directory; an empty `base` changes nothing).
    pub fn resolve_paths(&mut self, base: &Path, skip: &[&str]) {
        if base.as_os_str().is_empty() {
            return;
        }
        let keep = |key: &str| skip.contains(&key);
        if !keep("survey.point_clouds") {
            for p in &mut self.survey.point_clouds {
                *p = join(base, Path::new(p.as_str()))
                    .to_string_lossy()
                    .into_owned();
            }
        }
        if !keep("survey.dem") {
            for p in &mut self.survey.dem {
                *p = join(base, Path::new(p.as_str()))
                    .to_string_lossy()
                    .into_owned();
            }
        }
        let slots: [(&str, &mut PathBuf); 6] = [
            ("centerline.path", &mut self.centerline.path),
            ("sections.reference", &mut self.sections.reference),
            ("track.sections", &mut self.track.sections),
            ("synth.sections", &mut self.synth.sections),
            ("synth.out_dir", &mut self.synth.out_dir),
            ("project.out_dir", &mut self.project.out_dir),
        ];
        for (key, slot) in slots {
            if !keep(key) {
                *slot = join(base, slot);
            }
        }
        if !keep("routes") {
            for (k, r) in self.routes.iter_mut().enumerate() {
                // `--set routes.NAME.sections=…` (or by index) is the user's.
                if keep(&format!("routes.{}.sections", r.name))
                    || keep(&format!("routes.{k}.sections"))
                {
                    continue;
                }
                if let Some(s) = &mut r.sections {
                    *s = join(base, s);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_keys_join_the_base_and_others_stay() {
        let mut c = Config::default();
        c.sections.reference = PathBuf::new();
        c.centerline.path = "/abs/line.csv".into();
        c.survey.point_clouds = vec!["tiles/*.laz".into()];
        c.survey.dem = vec!["dtm/*.tif".into(), "/abs/dtm.tif".into()];
        c.resolve_paths(Path::new("/home/u/road"), &["track.sections"]);
        assert_eq!(c.survey.dem, vec!["/home/u/road/dtm/*.tif", "/abs/dtm.tif"]);
        assert_eq!(c.sections.reference, PathBuf::new());
        assert_eq!(c.centerline.path, PathBuf::from("/abs/line.csv"));
        assert_eq!(c.survey.point_clouds, vec!["/home/u/road/tiles/*.laz"]);
        assert_eq!(c.project.out_dir, PathBuf::from("/home/u/road/out"));
        assert_eq!(c.synth.out_dir, PathBuf::from("/home/u/road/data/survey"));
        // Skipped (set on the command line): relative to the working directory.
        assert_eq!(c.track.sections, PathBuf::from("data/appendix_a.csv"));
        // A config named without a directory changes nothing.
        let mut d = Config::default();
        d.resolve_paths(Path::new(""), &[]);
        assert_eq!(d, Config::default());
    }
}
