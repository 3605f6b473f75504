in float v_view_depth;
flat in uint v_class;
layout(location = 0) out uint o_class;
layout(location = 1) out float o_depth;

void main() {
  o_class = v_class;
  o_depth = v_view_depth;
}
