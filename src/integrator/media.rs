//! The media a ray travels inside: which dielectric solids enclose it.
//!
//! A ray from the camera starts in air (an empty stack). Refracting into a
//! closed dielectric pushes its material; refracting out of the innermost
//! one pops it. The index on each side of an interface is then the
//! relative one (glass in water bends by 1.6 / 1.33), and absorption is
//! that of the medium the ray is in, not of the last surface it crossed.
//!
//! Overlapping solids follow one rule: the most recently entered medium is
//! the current one. Leaving a medium that is not the current one (the ray
//! entered A, then B, and now crosses A's surface while still in B) is a
//! false interface: the ray goes straight on, unbent and unsplit, and A is
//! removed from the stack. A liquid modelled slightly overlapping the inside
//! of its glass thus meets one glass-liquid interface, at its own surface.
//!
//! The stack is a small fixed array, so a ray is `Copy` and tracing
//! allocates nothing; nesting deeper than [`MAX_NESTED_MEDIA`] treats the
//! extra solids as the deepest one kept.

/// The deepest nesting of dielectric solids that is tracked.
pub const MAX_NESTED_MEDIA: usize = 8;

/// Materials (world indices) of the solids enclosing a ray, innermost last.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MediumStack {
    materials: [u32; MAX_NESTED_MEDIA],
    len: u8,
}

impl MediumStack {
    /// Whether the ray is in air, inside no solid.
    #[inline]
    pub fn is_air(&self) -> bool {
        self.len == 0
    }

    /// The innermost medium, or `None` in air.
    pub fn current(&self) -> Option<usize> {
        (self.len > 0).then(|| self.materials[usize::from(self.len) - 1] as usize)
    }

    /// The medium outside the innermost one, or `None` for air.
    pub fn outside_current(&self) -> Option<usize> {
        (self.len > 1).then(|| self.materials[usize::from(self.len) - 2] as usize)
    }

    /// Whether `material` encloses the ray at any depth.
    pub fn contains(&self, material: usize) -> bool {
        self.materials[..usize::from(self.len)]
            .iter()
            .any(|m| *m as usize == material)
    }

    /// The stack after entering `material`.
    pub fn entered(&self, material: usize) -> MediumStack {
        let mut next = *self;
        if usize::from(next.len) < MAX_NESTED_MEDIA {
            next.materials[usize::from(next.len)] = material as u32;
            next.len += 1;
        }
        next
    }

    /// The stack after leaving `material` (the innermost occurrence of it).
    pub fn left(&self, material: usize) -> MediumStack {
        let mut next = *self;
        let used = usize::from(next.len);
        if let Some(position) = next.materials[..used]
            .iter()
            .rposition(|m| *m as usize == material)
        {
            next.materials.copy_within(position + 1..used, position);
            next.materials[used - 1] = 0;
            next.len -= 1;
        }
        next
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entering_and_leaving_nest() {
        let air = MediumStack::default();
        let water = air.entered(1);
        let glass_in_water = water.entered(2);
        assert_eq!(glass_in_water.current(), Some(2));
        assert_eq!(glass_in_water.outside_current(), Some(1));
        assert_eq!(glass_in_water.left(2), water);
        assert_eq!(water.left(1), air);
        assert_eq!(air.current(), None);
    }

    #[test]
    fn leaving_an_outer_medium_keeps_the_inner_one() {
        let overlap = MediumStack::default().entered(1).entered(2);
        let after = overlap.left(1);
        assert_eq!(after.current(), Some(2));
        assert_eq!(after.outside_current(), None);
        assert!(!after.contains(1));
    }

    #[test]
    fn nesting_beyond_the_limit_is_bounded() {
        let mut stack = MediumStack::default();
        for material in 0..20 {
            stack = stack.entered(material);
        }
        assert_eq!(stack.current(), Some(MAX_NESTED_MEDIA - 1));
    }
}
