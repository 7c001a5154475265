//! The report body's optional fields (estimate, detection, map object,
//! ground truth): a presence byte, then the value or zeros.

use super::bytes::{Reader, Writer};
use super::{Rejection, DETECTION, ESTIMATE, MAP_OBJECT, TRUTH};
use mmt_framework::geometry::{Cavity, Geometry, Plane};
use mmt_framework::plugin::{
    Detection, EstimateReport, GroundTruth, MapObject, Regression, Site, Transition, TrueZone,
    MAX_PARAMETERS,
};
use mmt_framework::signals::{Vec2, Vec3};

impl Reader<'_> {
    pub(super) fn take<const N: usize>(&mut self) -> [u8; N] {
        let mut out = [0; N];
        out.copy_from_slice(&self.buf[self.at..self.at + N]);
        self.at += N;
        out
    }
    pub(super) fn u8(&mut self) -> u8 {
        self.take::<1>()[0]
    }
    pub(super) fn u16(&mut self) -> u16 {
        u16::from_le_bytes(self.take())
    }
    pub(super) fn u64(&mut self) -> u64 {
        u64::from_le_bytes(self.take())
    }
    pub(super) fn f64(&mut self) -> f64 {
        f64::from_le_bytes(self.take())
    }
    pub(super) fn vec3(&mut self) -> Vec3 {
        Vec3::new(self.f64(), self.f64(), self.f64())
    }
    pub(super) fn present(&mut self) -> Result<bool, Rejection> {
        match self.u8() {
            0 => Ok(false),
            1 => Ok(true),
            _ => Err(Rejection::Malformed("presence byte is neither 0 nor 1")),
        }
    }
    pub(super) fn skip(&mut self, n: usize) {
        self.at += n;
    }
}

pub(super) fn write_estimate(w: &mut Writer, e: &Option<EstimateReport>) {
    let Some(e) = e else {
        return w.zeros(ESTIMATE);
    };
    w.u8(1);
    w.u16(e.submodel);
    w.u8(e.channel);
    w.u8(e.parameters);
    for t in e.theta {
        w.f64(t);
    }
    w.f64(e.error);
    for v in e.variance {
        w.f64(v);
    }
    for p in e.regression.phi {
        w.f64(p);
    }
    w.f64(e.regression.y);
}

pub(super) fn read_estimate(r: &mut Reader) -> Result<Option<EstimateReport>, Rejection> {
    if !r.present()? {
        r.skip(ESTIMATE - 1);
        return Ok(None);
    }
    let submodel = r.u16();
    let channel = r.u8();
    let parameters = r.u8();
    if parameters as usize > MAX_PARAMETERS {
        return Err(Rejection::Malformed(
            "more parameters than an estimate holds",
        ));
    }
    let mut theta = [0.0; MAX_PARAMETERS];
    for t in &mut theta {
        *t = r.f64();
    }
    let error = r.f64();
    let mut variance = [0.0; MAX_PARAMETERS];
    for v in &mut variance {
        *v = r.f64();
    }
    let mut regression = Regression::default();
    for p in &mut regression.phi {
        *p = r.f64();
    }
    regression.y = r.f64();
    Ok(Some(EstimateReport {
        submodel,
        channel,
        theta,
        parameters,
        error,
        variance,
        regression,
    }))
}

pub(super) fn transition_code(t: Transition) -> u8 {
    match t {
        Transition::SurfaceToFree => 0,
        Transition::CavityToFree => 1,
        Transition::FreeToSurface => 2,
        Transition::FreeToCavity => 3,
    }
}

pub(super) fn write_detection(w: &mut Writer, d: &Option<Detection>) {
    let Some(d) = d else {
        return w.zeros(DETECTION);
    };
    w.u8(1);
    w.f64(d.t);
    w.u8(match d.site {
        Site::Local => 0,
        Site::Remote => 1,
    });
    w.u16(d.submodel);
    w.u8(d.object.is_some() as u8);
    w.u16(d.object.unwrap_or(0));
    w.vec3(&d.position);
    w.u8(transition_code(d.transition));
}

pub(super) fn read_detection(r: &mut Reader) -> Result<Option<Detection>, Rejection> {
    if !r.present()? {
        r.skip(DETECTION - 1);
        return Ok(None);
    }
    let t = r.f64();
    let site = match r.u8() {
        0 => Site::Local,
        1 => Site::Remote,
        _ => return Err(Rejection::Malformed("unknown site")),
    };
    let submodel = r.u16();
    let has_object = r.present()?;
    let object = r.u16();
    let position = r.vec3();
    let transition = match r.u8() {
        0 => Transition::SurfaceToFree,
        1 => Transition::CavityToFree,
        2 => Transition::FreeToSurface,
        3 => Transition::FreeToCavity,
        _ => return Err(Rejection::Malformed("unknown transition")),
    };
    Ok(Some(Detection {
        t,
        site,
        submodel,
        object: has_object.then_some(object),
        position,
        transition,
    }))
}

pub(super) fn write_map_object(w: &mut Writer, m: &Option<MapObject>) {
    let Some(m) = m else {
        return w.zeros(MAP_OBJECT);
    };
    w.u8(1);
    w.u16(m.object);
    w.u16(m.submodel);
    let mut values = [0.0; 11];
    let kind = match m.geometry {
        Geometry::Free => 0,
        Geometry::Plane(p) => {
            values[..3].copy_from_slice(p.origin.as_slice());
            values[3..6].copy_from_slice(p.normal.as_slice());
            values[6..9].copy_from_slice(p.tangent.as_slice());
            values[9..].copy_from_slice(p.half_extents.as_slice());
            1
        }
        Geometry::Cavity(c) => {
            values[..2].copy_from_slice(c.centre.as_slice());
            values[2..4].copy_from_slice(c.clearance.as_slice());
            values[4] = c.top;
            values[5] = c.floor;
            values[6] = c.yaw;
            2
        }
    };
    w.u8(kind);
    for v in values {
        w.f64(v);
    }
}

pub(super) fn read_map_object(r: &mut Reader) -> Result<Option<MapObject>, Rejection> {
    if !r.present()? {
        r.skip(MAP_OBJECT - 1);
        return Ok(None);
    }
    let object = r.u16();
    let submodel = r.u16();
    let kind = r.u8();
    let mut v = [0.0; 11];
    for x in &mut v {
        *x = r.f64();
    }
    if !v.iter().all(|x| x.is_finite()) {
        return Err(Rejection::Malformed("non-finite map object"));
    }
    let geometry = match kind {
        0 => Geometry::Free,
        1 => Geometry::Plane(Plane {
            origin: Vec3::new(v[0], v[1], v[2]),
            normal: Vec3::new(v[3], v[4], v[5]),
            tangent: Vec3::new(v[6], v[7], v[8]),
            half_extents: Vec2::new(v[9], v[10]),
        }),
        2 => Geometry::Cavity(Cavity {
            centre: Vec2::new(v[0], v[1]),
            clearance: Vec2::new(v[2], v[3]),
            top: v[4],
            floor: v[5],
            yaw: v[6],
        }),
        _ => return Err(Rejection::Malformed("unknown map geometry")),
    };
    Ok(Some(MapObject {
        object,
        submodel,
        geometry,
    }))
}

pub(super) fn write_truth(w: &mut Writer, g: &Option<GroundTruth>) {
    let Some(g) = g else {
        return w.zeros(TRUTH);
    };
    w.u8(1);
    w.u8(match g.zone {
        TrueZone::Free => 0,
        TrueZone::Surface => 1,
        TrueZone::Cavity => 2,
        TrueZone::Transition => 3,
    });
    w.u8(g.object.is_some() as u8);
    w.u16(g.object.unwrap_or(0));
    w.f64(g.mass);
    w.f64(g.kinetic_friction);
    w.f64(g.static_friction);
}

pub(super) fn read_truth(r: &mut Reader) -> Result<Option<GroundTruth>, Rejection> {
    if !r.present()? {
        r.skip(TRUTH - 1);
        return Ok(None);
    }
    let zone = match r.u8() {
        0 => TrueZone::Free,
        1 => TrueZone::Surface,
        2 => TrueZone::Cavity,
        3 => TrueZone::Transition,
        _ => return Err(Rejection::Malformed("unknown zone")),
    };
    let has_object = r.present()?;
    let object = r.u16();
    Ok(Some(GroundTruth {
        zone,
        object: has_object.then_some(object),
        mass: r.f64(),
        kinetic_friction: r.f64(),
        static_friction: r.f64(),
    }))
}
