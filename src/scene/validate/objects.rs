//! `objects`: shapes with their material and transform, groups flattened
//! into primitives that share the composed transform. A hyperboloid is the
//! report's compound: the surface plus, with `caps`, two discs.

use super::materials::MaterialTable;
use super::{MAX_GROUP_DEPTH, PathText, Validator, field};
use crate::accel::{CappedHyperboloid, Primitive, PrimitiveShape};
use crate::geometry::shapes::{Disc, HyperboloidSurface, Plane, Rectangle, Shape, Sphere};
use crate::geometry::transform::Transform;
use crate::scene::assets::AssetRequests;
use crate::scene::description::ObjectDescription;
use crate::shading::material::DEFAULT_MATERIAL_NAME;
use crate::world::SceneElement;

/// What validating objects builds up.
pub(super) struct ObjectContext<'a, 'd> {
    pub materials: &'a mut MaterialTable<'d>,
    pub assets: &'a mut AssetRequests,
    pub primitives: &'a mut Vec<Primitive>,
    pub transforms: &'a mut Vec<Transform>,
    pub elements: &'a mut Vec<SceneElement>,
    /// How many groups enclose the object being validated.
    pub group_depth: usize,
}

impl Validator<'_> {
    /// Validates one object (a group recursively) and appends its
    /// primitives; `parent_transform` and `inherited_material` come from
    /// the enclosing group.
    pub(super) fn object(
        &mut self,
        object: &ObjectDescription,
        path: &str,
        parent_transform: Option<&Transform>,
        inherited_material: Option<&str>,
        context: &mut ObjectContext,
    ) {
        let (material_name, transform_description) = match object {
            ObjectDescription::Sphere(d) => (&d.material, d.transform.as_ref()),
            ObjectDescription::Plane(d) => (&d.material, d.transform.as_ref()),
            ObjectDescription::Rectangle(d) => (&d.material, d.transform.as_ref()),
            ObjectDescription::Disc(d) => (&d.material, d.transform.as_ref()),
            ObjectDescription::Hyperboloid(d) => (&d.material, d.transform.as_ref()),
            ObjectDescription::Mesh(d) => (&d.material, d.transform.as_ref()),
            ObjectDescription::Group(d) => (&d.material, d.transform.as_ref()),
        };
        let Ok(transform) = self.transform(transform_description.map(|t| &**t), path, parent_transform)
        else {
            return;
        };
        let material_name = material_name
            .as_deref()
            .or(inherited_material)
            .unwrap_or(DEFAULT_MATERIAL_NAME);

        if let ObjectDescription::Group(group) = object {
            if context.group_depth >= MAX_GROUP_DEPTH {
                self.error(
                    path,
                    format!("groups nest at most {MAX_GROUP_DEPTH} deep; this group is deeper; flatten the hierarchy"),
                );
                return;
            }
            context.group_depth += 1;
            for (index, member) in group.objects.iter().enumerate() {
                let member_path = format!("{path}.objects[{index}]");
                self.object(
                    member,
                    &member_path,
                    transform.as_ref(),
                    Some(material_name),
                    context,
                );
            }
            context.group_depth -= 1;
            if group.objects.is_empty() {
                self.warning(path, "group has no objects");
            }
            return;
        }

        let material_path = field(path, "material");
        let material = self.material(material_name, material_path, context.materials, context.assets);
        context.elements.push(SceneElement {
            path: path.to_string(),
            location: self.source_map.locate(path),
        });
        let element = context.elements.len() as u32 - 1;
        // (shape, closed, cap material) of a valid object.
        let built: Option<(PrimitiveShape, bool, usize)> = match object {
            ObjectDescription::Sphere(d) => {
                let center = self.point(field(path, "center"), d.center);
                let radius = self.positive(field(path, "radius"), d.radius, "radius");
                Some((
                    PrimitiveShape::Single(Shape::Sphere(Sphere { center, radius })),
                    true,
                    material,
                ))
            }
            ObjectDescription::Plane(d) => {
                let point = self.point(field(path, "point"), d.point);
                let normal = self.direction(field(path, "normal"), d.normal);
                Some((
                    PrimitiveShape::Single(Shape::Plane(Plane::new(point, normal))),
                    false,
                    material,
                ))
            }
            ObjectDescription::Rectangle(d) => {
                let center = self.point(field(path, "center"), d.center);
                let edge_u = self.point(field(path, "edge_u"), d.edge_u);
                let edge_v = self.point(field(path, "edge_v"), d.edge_v);
                match Rectangle::new(center, edge_u, edge_v) {
                    Some(rectangle) => Some((
                        PrimitiveShape::Single(Shape::Rectangle(rectangle)),
                        false,
                        material,
                    )),
                    None => {
                        self.error(
                            field(path, "edge_u"),
                            "edge_u and edge_v must be non-zero and not parallel",
                        );
                        None
                    }
                }
            }
            ObjectDescription::Disc(d) => {
                let center = self.point(field(path, "center"), d.center);
                let normal = self.direction(field(path, "normal"), d.normal);
                let radius = self.positive(field(path, "radius"), d.radius, "radius");
                let disc = Disc {
                    center,
                    normal,
                    radius,
                };
                Some((PrimitiveShape::Single(Shape::Disc(disc)), false, material))
            }
            ObjectDescription::Hyperboloid(d) => {
                let waist_radius = self.positive(field(path, "waist_radius"), d.waist_radius, "waist_radius");
                let slope = self.non_negative(field(path, "slope"), d.slope, "slope");
                let y_ok =
                    self.finite(field(path, "y_min"), d.y_min) & self.finite(field(path, "y_max"), d.y_max);
                if y_ok && d.y_min >= d.y_max {
                    self.error(
                        field(path, "y_max"),
                        format!(
                            "y_max ({}) must be greater than y_min ({}); the surface would be empty",
                            d.y_max, d.y_min
                        ),
                    );
                }
                let surface = HyperboloidSurface {
                    waist_radius,
                    slope,
                    y_min: d.y_min,
                    y_max: d.y_max,
                };
                if d.caps {
                    let cap_material = match &d.cap_material {
                        Some(name) => self.material(
                            name,
                            field(path, "cap_material"),
                            context.materials,
                            context.assets,
                        ),
                        None => material,
                    };
                    Some((
                        PrimitiveShape::CappedHyperboloid(CappedHyperboloid::new(surface)),
                        true,
                        cap_material,
                    ))
                } else {
                    let shape = PrimitiveShape::Single(Shape::HyperboloidSurface(surface));
                    Some((shape, false, material))
                }
            }
            ObjectDescription::Mesh(d) => {
                // Materials of the OBJ's groups, checked now; the file's
                // groups are known only once the asset pass reads it.
                let mut group_materials = Vec::new();
                for (group, name) in &d.materials {
                    let entry = format!("{}.materials.{group}", path);
                    let index = self.material(name, entry.as_str(), context.materials, context.assets);
                    group_materials.push((group.clone(), index as u32, entry));
                }
                let request = context.assets.request_mesh(
                    &d.path,
                    &field(path, "path").text(),
                    d.smooth,
                    context.primitives.len() as u32,
                    group_materials,
                );
                // The mesh index and closedness are filled in by the asset pass.
                Some((PrimitiveShape::Mesh(request), false, material))
            }
            ObjectDescription::Group(_) => unreachable!("groups return above"),
        };
        if let Some((shape, closed, cap_material)) = built {
            let transform_index = transform.map(|t| {
                context.transforms.push(t);
                context.transforms.len() as u32 - 1
            });
            context.primitives.push(Primitive::new(
                shape,
                transform_index,
                (material as u32, cap_material as u32),
                element,
                closed,
            ));
        }
    }
}
