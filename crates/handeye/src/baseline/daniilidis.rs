//! Daniilidis (1999): rotation and translation together, with dual quaternions.
//!
//! A motion's dual quaternion is `(q, q')` with `q' = ½ (0, t) q`. Each
//! motion gives six linear equations `S (q_X; q'_X) = 0` (his eq. 31); the
//! solution is the combination of the two right singular vectors of the
//! smallest singular values that is a unit dual quaternion.
//!
//! q and -q are the same rotation, but the equations are not invariant to
//! flipping one side's sign: B's sign is chosen so that its scalar part has
//! the sign of A's (they are equal for a consistent motion). Getting this
//! wrong is the q/-q bug OpenCV fixed in 2024 (regression 24871).

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};

use super::Motion;
use crate::linalg::{Rows, smallest_right_vectors};
use crate::rotation::skew;

fn dual(p: &Isometry3<f64>) -> (Quaternion<f64>, Quaternion<f64>) {
    let q = *p.rotation.quaternion();
    let t = p.translation.vector;
    let tq = Quaternion::new(0.0, t.x, t.y, t.z);
    (q, tq * q * 0.5)
}

fn wxyz(q: &[f64]) -> Quaternion<f64> {
    Quaternion::new(q[0], q[1], q[2], q[3])
}

pub(crate) fn daniilidis(motions: &[Motion]) -> Option<Isometry3<f64>> {
    let mut t = Rows::new(8);
    for m in motions {
        let (a, a2) = dual(&m.a);
        let (mut b, mut b2) = dual(&m.b);
        if a.w * b.w < 0.0 {
            b = -b;
            b2 = -b2;
        }
        let (av, bv, a2v, b2v) =
            (a.vector().into_owned(), b.vector().into_owned(), a2.vector().into_owned(), b2.vector().into_owned());
        let d = av - bv;
        let s = skew(&(av + bv));
        let d2 = a2v - b2v;
        let s2 = skew(&(a2v + b2v));
        for r in 0..3 {
            t.push(&[d[r], s[(r, 0)], s[(r, 1)], s[(r, 2)], 0.0, 0.0, 0.0, 0.0]);
        }
        for r in 0..3 {
            t.push(&[d2[r], s2[(r, 0)], s2[(r, 1)], s2[(r, 2)], d[r], s[(r, 0)], s[(r, 1)], s[(r, 2)]]);
        }
    }
    let v = smallest_right_vectors(&t, 2)?;
    let (v7, v8) = (&v[1], &v[0]);
    let (u1, w1) = (wxyz(&v7[..4]), wxyz(&v7[4..]));
    let (u2, w2) = (wxyz(&v8[..4]), wxyz(&v8[4..]));
    let dot = |p: &Quaternion<f64>, q: &Quaternion<f64>| p.coords.dot(&q.coords);
    // λ1 v7 + λ2 v8 with (λ1 u1 + λ2 u2)·(λ1 w1 + λ2 w2) = 0 and |λ1 u1 + λ2 u2| = 1.
    let (qa, qb, qc) = (dot(&u1, &w1), dot(&u1, &w2) + dot(&u2, &w1), dot(&u2, &w2));
    let norm_of = |s: f64| s * s * dot(&u1, &u1) + 2.0 * s * dot(&u1, &u2) + dot(&u2, &u2);
    let (l1, l2) = if qa.abs() < 1e-12 {
        // Degenerate quadratic: λ1 = 0 or linear root.
        if qb.abs() < 1e-12 {
            (0.0, 1.0 / dot(&u2, &u2).sqrt())
        } else {
            let s = -qc / qb;
            let l2 = 1.0 / norm_of(s).sqrt();
            (s * l2, l2)
        }
    } else {
        let disc = (qb * qb - 4.0 * qa * qc).max(0.0).sqrt();
        let (s1, s2) = ((-qb + disc) / (2.0 * qa), (-qb - disc) / (2.0 * qa));
        let s = if norm_of(s1) > norm_of(s2) { s1 } else { s2 };
        let l2 = 1.0 / norm_of(s).sqrt();
        (s * l2, l2)
    };
    let q = u1 * l1 + u2 * l2;
    let q2 = w1 * l1 + w2 * l2;
    let rot = UnitQuaternion::from_quaternion(q);
    // t = 2 q' q*
    let tq = q2 * q.conjugate() * 2.0;
    let tr = Vector3::new(tq.i, tq.j, tq.k);
    tr.iter().all(|x| x.is_finite()).then(|| Isometry3::from_parts(Translation3::from(tr), rot))
}
