// POV-Ray twin of lambert.ron, for docs/povray-check/run.sh.
// right -x makes POV-Ray's left-handed camera see the right-handed scene the
// way rtx does; angle is the horizontal field of view matching rtx's
// vertical 40 degrees at 4:3 (2 atan(4/3 tan 20 deg) = 51.7595 degrees).
#version 3.7;
global_settings { assumed_gamma 1.0 ambient_light rgb 0 }
background { color rgb 0 }
camera {
  perspective
  location <0, 2, 6>
  look_at <0, 0.8, 0>
  right -x * 4 / 3
  up y
  angle 51.7595
}
light_source { <3, 5, 4> color rgb 1 }
#declare Matte = texture { pigment { color rgb 0.8 } finish { ambient 0 diffuse 1 specular 0 phong 0 } };
plane { y, 0 texture { Matte } }
sphere { <0, 0.8, 0>, 0.8 texture { Matte } }
sphere { <-1.6, 0.4, 1.0>, 0.4 texture { pigment { color rgb <0.8, 0.2, 0.1> } finish { ambient 0 diffuse 1 specular 0 phong 0 } } }
sphere { <1.5, 0.5, 1.2>, 0.5 texture { pigment { color rgb <0.1, 0.3, 0.8> } finish { ambient 0 diffuse 1 specular 0 phong 0.5 phong_size 40 } } }
