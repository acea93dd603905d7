<?xml version="1.0" encoding="utf-8"?>
<!-- Parallax's default scene: a Cornell box built from Mitsuba's analytic rectangle and
     cube shapes, so it needs no mesh files. Written for the project (CC0). The room is
     the cube [-1, 1]^3, open toward the camera at +z; colours are linear sRGB. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="256"/>

    <integrator type="path">
        <integer name="max_depth" value="-1"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="39.3"/>
        <string name="fov_axis" value="x"/>
        <transform name="to_world">
            <lookat origin="0, 0, 3.9" target="0, 0, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <bsdf type="diffuse" id="white">
        <rgb name="reflectance" value="0.725, 0.71, 0.68"/>
    </bsdf>
    <bsdf type="diffuse" id="red">
        <rgb name="reflectance" value="0.63, 0.065, 0.05"/>
    </bsdf>
    <bsdf type="diffuse" id="green">
        <rgb name="reflectance" value="0.14, 0.45, 0.091"/>
    </bsdf>

    <!-- Walls: a rectangle is [-1, 1]^2 at z = 0 facing +z; rotations turn it inward. -->
    <shape type="rectangle" id="floor">
        <transform name="to_world">
            <rotate x="1" angle="-90"/>
            <translate y="-1"/>
        </transform>
        <ref id="white"/>
    </shape>
    <shape type="rectangle" id="ceiling">
        <transform name="to_world">
            <rotate x="1" angle="90"/>
            <translate y="1"/>
        </transform>
        <ref id="white"/>
    </shape>
    <shape type="rectangle" id="back">
        <transform name="to_world">
            <translate z="-1"/>
        </transform>
        <ref id="white"/>
    </shape>
    <shape type="rectangle" id="left">
        <transform name="to_world">
            <rotate y="1" angle="90"/>
            <translate x="-1"/>
        </transform>
        <ref id="red"/>
    </shape>
    <shape type="rectangle" id="right">
        <transform name="to_world">
            <rotate y="1" angle="-90"/>
            <translate x="1"/>
        </transform>
        <ref id="green"/>
    </shape>

    <shape type="rectangle" id="light">
        <transform name="to_world">
            <scale value="0.25"/>
            <rotate x="1" angle="90"/>
            <translate y="0.99"/>
        </transform>
        <ref id="white"/>
        <emitter type="area">
            <rgb name="radiance" value="17, 12, 4"/>
        </emitter>
    </shape>

    <shape type="cube" id="tall_box">
        <transform name="to_world">
            <scale x="0.3" y="0.6" z="0.3"/>
            <rotate y="1" angle="20"/>
            <translate x="-0.35" y="-0.4" z="-0.3"/>
        </transform>
        <ref id="white"/>
    </shape>
    <shape type="cube" id="short_box">
        <transform name="to_world">
            <scale value="0.3"/>
            <rotate y="1" angle="-18"/>
            <translate x="0.35" y="-0.7" z="0.3"/>
        </transform>
        <ref id="white"/>
    </shape>
</scene>
