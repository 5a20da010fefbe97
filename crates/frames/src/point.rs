//! Points and free vectors tagged with the frame they are expressed in.

use std::fmt;
use std::marker::PhantomData;
use std::ops::{Add, AddAssign, Mul, Neg, Sub};

use nalgebra::{Point3, Vector3};

use crate::Frame;

/// A position expressed in frame `F` (metres): Drake's `p_FoQ_F`, written `p_F` here.
///
/// Points of different frames cannot be mixed; a point moves between frames
/// only through a [`Transform`](crate::Transform).
pub struct Point<F: Frame> {
    coords: Point3<f64>,
    frame: PhantomData<F>,
}

/// A free vector (a displacement or direction) expressed in frame `F`.
///
/// Transforms rotate vectors but do not translate them.
pub struct Vector<F: Frame> {
    coords: Vector3<f64>,
    frame: PhantomData<F>,
}

impl<F: Frame> Point<F> {
    /// A point from its coordinates in `F`.
    pub fn new(x: f64, y: f64, z: f64) -> Self {
        Self::from_nalgebra(Point3::new(x, y, z))
    }

    /// Tags raw nalgebra coordinates as being in frame `F`.
    pub fn from_nalgebra(coords: Point3<f64>) -> Self {
        Self { coords, frame: PhantomData }
    }

    /// The frame's origin.
    pub fn origin() -> Self {
        Self::new(0.0, 0.0, 0.0)
    }

    /// The raw coordinates, leaving the type system: name the result `p_F`.
    pub fn coords(&self) -> Point3<f64> {
        self.coords
    }

    /// The coordinates as an array `[x, y, z]`.
    pub fn to_array(&self) -> [f64; 3] {
        [self.coords.x, self.coords.y, self.coords.z]
    }

    /// The vector from the frame's origin to this point.
    pub fn to_vector(&self) -> Vector<F> {
        Vector::from_nalgebra(self.coords.coords)
    }

    /// True when all three coordinates are finite.
    pub fn is_finite(&self) -> bool {
        self.coords.iter().all(|c| c.is_finite())
    }
}

impl<F: Frame> Vector<F> {
    /// A vector from its components in `F`.
    pub fn new(x: f64, y: f64, z: f64) -> Self {
        Self::from_nalgebra(Vector3::new(x, y, z))
    }

    /// Tags a raw nalgebra vector as being in frame `F`.
    pub fn from_nalgebra(coords: Vector3<f64>) -> Self {
        Self { coords, frame: PhantomData }
    }

    /// The raw components, leaving the type system.
    pub fn coords(&self) -> Vector3<f64> {
        self.coords
    }

    /// The components as an array `[x, y, z]`.
    pub fn to_array(&self) -> [f64; 3] {
        [self.coords.x, self.coords.y, self.coords.z]
    }

    /// The Euclidean norm.
    pub fn norm(&self) -> f64 {
        self.coords.norm()
    }

    /// The dot product with another vector of the same frame.
    pub fn dot(&self, other: &Self) -> f64 {
        self.coords.dot(&other.coords)
    }
}

// Manual impls: derives would demand `F: Clone` etc. of the marker only by accident.
impl<F: Frame> Clone for Point<F> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<F: Frame> Copy for Point<F> {}
impl<F: Frame> Clone for Vector<F> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<F: Frame> Copy for Vector<F> {}
impl<F: Frame> PartialEq for Point<F> {
    fn eq(&self, other: &Self) -> bool {
        self.coords == other.coords
    }
}
impl<F: Frame> PartialEq for Vector<F> {
    fn eq(&self, other: &Self) -> bool {
        self.coords == other.coords
    }
}

impl<F: Frame> fmt::Debug for Point<F> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "p_{}({}, {}, {})", F::NAME, self.coords.x, self.coords.y, self.coords.z)
    }
}
impl<F: Frame> fmt::Debug for Vector<F> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "v_{}({}, {}, {})", F::NAME, self.coords.x, self.coords.y, self.coords.z)
    }
}

/// Point plus displacement, both in `F`.
impl<F: Frame> Add<Vector<F>> for Point<F> {
    type Output = Point<F>;
    fn add(self, rhs: Vector<F>) -> Point<F> {
        Point::from_nalgebra(self.coords + rhs.coords)
    }
}

/// The displacement between two points of `F`.
impl<F: Frame> Sub<Point<F>> for Point<F> {
    type Output = Vector<F>;
    fn sub(self, rhs: Point<F>) -> Vector<F> {
        Vector::from_nalgebra(self.coords - rhs.coords)
    }
}

impl<F: Frame> Add for Vector<F> {
    type Output = Vector<F>;
    fn add(self, rhs: Vector<F>) -> Vector<F> {
        Vector::from_nalgebra(self.coords + rhs.coords)
    }
}
impl<F: Frame> AddAssign for Vector<F> {
    fn add_assign(&mut self, rhs: Vector<F>) {
        self.coords += rhs.coords;
    }
}
impl<F: Frame> Sub for Vector<F> {
    type Output = Vector<F>;
    fn sub(self, rhs: Vector<F>) -> Vector<F> {
        Vector::from_nalgebra(self.coords - rhs.coords)
    }
}
impl<F: Frame> Neg for Vector<F> {
    type Output = Vector<F>;
    fn neg(self) -> Vector<F> {
        Vector::from_nalgebra(-self.coords)
    }
}
impl<F: Frame> Mul<f64> for Vector<F> {
    type Output = Vector<F>;
    fn mul(self, s: f64) -> Vector<F> {
        Vector::from_nalgebra(self.coords * s)
    }
}
