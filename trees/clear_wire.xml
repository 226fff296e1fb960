<?xml version="1.0" encoding="UTF-8"?>
<!-- clear_wire, the mission, as a tree file: the same tree as trees/clear_wire.py (docs/mission.md
     has the diagram and the policy; tests/trees/test_xml_tree.py ticks both against the same fakes).
     The Python helpers are SubTrees: Perceive, LookAfterRelease, ClearPath, ParkWireArm,
     Confirm, FinalLook, SafeAbort
     (trees/common.py's settle_and_sense is two nodes spliced into their sequence: written out).
     {@key} is a mission parameter (skills.context.MissionParams; *_ms: a *_s in milliseconds).
     Run: wireclear mission run trees/clear_wire.xml; edit: Groot2 (`wireclear mission palette`). -->
<root BTCPP_format="4" main_tree_to_execute="clear_wire">
  <BehaviorTree ID="clear_wire">
    <Fallback name="clear_wire">
      <!-- the guard: devices alive, no e-stop, re-checked every tick -->
      <ReactiveSequence name="Guarded mission">
        <DeviceAlive/>
        <NoEstop/>
        <Fallback name="Mission or safe abort">
          <Sequence name="Mission">
            <RetryUntilSuccessful name="Next candidate" num_attempts="{@candidate_attempts}">
              <Sequence name="Attempt">
                <!-- a refusal ends the retries at once: the next attempt fails here -->
                <NotRefused/>
                <SubTree ID="Perceive" what="Perceive"/>
                <Fallback name="Path clear or clear it">
                  <PathClear name="Already clear?"/>
                  <Sequence name="Clearable, then clear it">
                    <Clearable/>
                    <SubTree ID="ClearPath"/>
                  </Sequence>
                </Fallback>
                <Fallback name="Take the target or put the wire back">
                  <RetryUntilSuccessful name="Target grasp retries" num_attempts="{@target_grasp_attempts}">
                    <Timeout msec="{@motion_timeout_ms}">
                      <GraspTarget/>
                    </Timeout>
                  </RetryUntilSuccessful>
                  <Sequence name="Wire in the way">
                    <Timeout msec="{@motion_timeout_ms}">
                      <Release name="Put the wire back"/>
                    </Timeout>
                    <SubTree ID="LookAfterRelease" what="Look at the wire put back"/>
                    <ForceSuccess name="Best effort: out of view ">
                      <Timeout msec="{@motion_timeout_ms}">
                        <GoHome name="Both arms out of the view" arms="both" retreat_if_stuck="true"/>
                      </Timeout>
                    </ForceSuccess>
                    <AlwaysFailure name="Try another candidate"/>
                  </Sequence>
                </Fallback>
              </Sequence>
            </RetryUntilSuccessful>
            <Fallback name="Extract">
              <Timeout msec="{@motion_timeout_ms}">
                <ExtractTarget/>
              </Timeout>
              <Sequence name="Shorter, then out of the wire's way">
                <Timeout msec="{@motion_timeout_ms}">
                  <ExtractTarget name="Extract a shorter way" distance_m="{@extract_short_m}"/>
                </Timeout>
                <!-- the released wire springs back: after the short extraction the target goes home first -->
                <ForceSuccess name="Best effort: carry">
                  <Timeout msec="{@motion_timeout_ms}">
                    <GoHome name="Carry the target home" arms="target"/>
                  </Timeout>
                </ForceSuccess>
              </Sequence>
            </Fallback>
            <Timeout msec="{@motion_timeout_ms}">
              <Release name="Release the wire"/>
            </Timeout>
            <SubTree ID="LookAfterRelease" what="Look at the released wire"/>
            <ForceSuccess name="Best effort: park">
              <SubTree ID="ParkWireArm"/>
            </ForceSuccess>
            <SubTree ID="Confirm"/>
          </Sequence>
          <SubTree ID="SafeAbort"/>
        </Fallback>
      </ReactiveSequence>
      <!-- after the guard halted the mission: once every device is back and the e-stop released
           (10 s on the mission clock at most), the safe abort still runs -->
      <Sequence name="After a halt">
        <WasHalted guard="Guarded mission"/>
        <Timeout msec="10000">
          <ReactiveSequence name="While an arm answers">
            <ReactiveFallback name="Either arm answering?">
              <DeviceAlive name="Left arm alive?" devices="left"/>
              <DeviceAlive name="Right arm alive?" devices="right"/>
            </ReactiveFallback>
            <FailureIsRunning name="Until back">
              <ReactiveSequence name="Devices back and e-stop released">
                <DeviceAlive name="All devices back?"/>
                <NoEstop name="E-stop released?"/>
              </ReactiveSequence>
            </FailureIsRunning>
          </ReactiveSequence>
        </Timeout>
        <ReactiveSequence name="Safe abort after a halt">
          <DeviceAlive/>
          <NoEstop/>
          <SubTree ID="SafeAbort"/>
        </ReactiveSequence>
      </Sequence>
    </Fallback>
  </BehaviorTree>

  <!-- trees.common.perceive: settle, sense, estimate; re-sense while the estimate is poor -->
  <BehaviorTree ID="Perceive">
    <RetryUntilSuccessful name="{what} (re-sense on poor estimate)" num_attempts="{@resense_attempts}">
      <Sequence name="{what}: sense and estimate">
        <Timeout msec="{@motion_timeout_ms}">
          <Settle/>
        </Timeout>
        <Timeout msec="{@capture_timeout_ms}">
          <SenseWire/>
        </Timeout>
        <Estimate/>
        <EstimateGood/>
      </Sequence>
    </RetryUntilSuccessful>
  </BehaviorTree>

  <!-- trees.common.look_after_release: one best-effort look at the wire just let go of -->
  <BehaviorTree ID="LookAfterRelease">
    <ForceSuccess name="Best effort: {what}">
      <Sequence name="{what}">
        <Timeout msec="{@motion_timeout_ms}">
          <Settle/>
        </Timeout>
        <Timeout msec="{@capture_timeout_ms}">
          <SenseWire/>
        </Timeout>
        <Estimate name="Estimate the released wire" after_release="true"/>
      </Sequence>
    </ForceSuccess>
  </BehaviorTree>

  <!-- trees.clear_wire.clear_path: choose a candidate with an arm assignment, grasp, move, verify -->
  <BehaviorTree ID="ClearPath">
    <Sequence name="Clear the path">
      <RetryUntilSuccessful name="Next feasible candidate" num_attempts="{@plan_attempts}">
        <Sequence name="Simulate and allocate">
          <Simulate/>
          <Allocate/>
        </Sequence>
      </RetryUntilSuccessful>
      <Fallback name="Grasp the wire">
        <RetryUntilSuccessful name="Retry grasp" num_attempts="{@grasp_retries}">
          <Timeout msec="{@motion_timeout_ms}">
            <GraspWire role="primary"/>
          </Timeout>
        </RetryUntilSuccessful>
        <Timeout msec="{@motion_timeout_ms}">
          <GraspWire role="swapped"/>
        </Timeout>
      </Fallback>
      <Fallback name="Move and verify, or put back">
        <Sequence name="Move and verify">
          <Timeout msec="{@motion_timeout_ms}">
            <MoveWire/>
          </Timeout>
          <SubTree ID="Perceive" what="Re-sense"/>
          <Fallback name="Clear, or the target reachable past it">
            <PathClear name="Clear after the move?"/>
            <Timeout msec="{@motion_timeout_ms}">
              <TargetReachable/>
            </Timeout>
          </Fallback>
        </Sequence>
        <Sequence name="Put back">
          <Timeout msec="{@motion_timeout_ms}">
            <Release/>
          </Timeout>
          <SubTree ID="LookAfterRelease" what="Look at the put-back wire"/>
          <ForceSuccess name="Best effort: out of view">
            <Timeout msec="{@motion_timeout_ms}">
              <GoHome name="Wire arm out of the view" arms="wire" retreat_if_stuck="true"/>
            </Timeout>
          </ForceSuccess>
          <AlwaysFailure name="Try the next candidate"/>
        </Sequence>
      </Fallback>
    </Sequence>
  </BehaviorTree>

  <!-- trees.clear_wire.park_wire_arm: the wire arm home, else the part home first, then the wire arm -->
  <BehaviorTree ID="ParkWireArm">
    <Fallback name="Park">
      <Timeout msec="{@motion_timeout_ms}">
        <GoHome name="Park the wire arm" arms="wire" retreat_if_stuck="true"/>
      </Timeout>
      <Sequence name="The part home first">
        <Timeout msec="{@motion_timeout_ms}">
          <GoHome name="Carry the part home" arms="target"/>
        </Timeout>
        <Timeout msec="{@motion_timeout_ms}">
          <GoHome name="Park the wire arm after the part" arms="wire" retreat_if_stuck="true"/>
        </Timeout>
      </Sequence>
    </Fallback>
  </BehaviorTree>

  <!-- trees.clear_wire.confirm: the wire as last seen well since the release is off the part and
       both tools; seen by neither look, the part is carried home and the wire looked at again -->
  <BehaviorTree ID="Confirm">
    <Sequence name="Confirm">
      <SubTree ID="FinalLook" name="Best effort: final look" what="Final look"/>
      <Fallback name="Seen since the release">
        <SeenSinceRelease/>
        <Sequence name="The part out of the view, look again">
          <!-- best effort: on the slides the way home is often blocked part way -->
          <ForceSuccess name="Best effort: carry out of the view">
            <Timeout msec="{@motion_timeout_ms}">
              <GoHome name="Carry the part out of the view" arms="target"/>
            </Timeout>
          </ForceSuccess>
          <SubTree ID="FinalLook" name="Best effort: look again" what="Look again"/>
          <SeenSinceRelease name="Wire seen since the release, at last?"/>
        </Sequence>
      </Fallback>
      <WireOffArms/>
    </Sequence>
  </BehaviorTree>

  <!-- trees.clear_wire.final_look: one best-effort look; a poor estimate keeps the last good one
       (the SubTree's name names its root: "Best effort: final look") -->
  <BehaviorTree ID="FinalLook">
    <ForceSuccess name="Best effort: {what}">
      <Sequence name="{what}">
        <Timeout msec="{@motion_timeout_ms}">
          <Settle/>
        </Timeout>
        <Timeout msec="{@capture_timeout_ms}">
          <SenseWire/>
        </Timeout>
        <Estimate name="Estimate the final wire" keep_good="true"/>
      </Sequence>
    </ForceSuccess>
  </BehaviorTree>

  <!-- trees.clear_wire.safe_abort: release first, then home; each step best effort -->
  <BehaviorTree ID="SafeAbort">
    <Sequence name="Safe abort">
      <NotRefused name="Not refused with nothing moved?" at_rest="true"/>
      <ForceSuccess name="Best effort: wire">
        <Timeout msec="{@motion_timeout_ms}">
          <Release name="Let go of the wire" unload="false"/>
        </Timeout>
      </ForceSuccess>
      <ForceSuccess name="Best effort: grippers">
        <Timeout msec="{@motion_timeout_ms}">
          <Release name="Open both grippers" sides="left;right" back_off="false" keep_extracted="true"/>
        </Timeout>
      </ForceSuccess>
      <ForceSuccess name="Best effort: home">
        <Timeout msec="{@motion_timeout_ms}">
          <GoHome name="Home both arms" arms="both" keep_extracted="true"/>
        </Timeout>
      </ForceSuccess>
      <AlwaysFailure name="Mission aborted"/>
    </Sequence>
  </BehaviorTree>

  <!-- for Groot2: `wireclear mission palette` writes the skills' part (a test keeps it current) -->
  <TreeNodesModel>
    <Action ID="Settle">
      <input_port name="duration_s" type="double">a number (unset: the skill's own default)</input_port>
    </Action>
    <Action ID="SenseWire"/>
    <Action ID="Estimate">
      <input_port name="after_release" type="bool" default="false">true | false</input_port>
      <input_port name="keep_good" type="bool" default="false">true | false</input_port>
    </Action>
    <Action ID="Clearable"/>
    <Action ID="Simulate"/>
    <Action ID="Allocate"/>
    <Action ID="GraspWire">
      <input_port name="role" type="std::string" default="primary">primary | swapped</input_port>
    </Action>
    <Action ID="MoveWire"/>
    <Action ID="TargetReachable"/>
    <Action ID="GraspTarget"/>
    <Action ID="ExtractTarget">
      <input_port name="distance_m" type="double">a number (unset: the skill's own default)</input_port>
    </Action>
    <Action ID="Release">
      <input_port name="sides" type="std::string">left | right, or several separated by ';' (unset: the skill's own default)</input_port>
      <input_port name="back_off" type="bool" default="true">true | false</input_port>
      <input_port name="unload" type="bool" default="true">true | false</input_port>
      <input_port name="keep_extracted" type="bool" default="false">true | false</input_port>
    </Action>
    <Action ID="GoHome">
      <input_port name="arms" type="std::string" default="both">both | target | wire</input_port>
      <input_port name="retreat_if_stuck" type="bool" default="false">true | false</input_port>
      <input_port name="keep_extracted" type="bool" default="false">true | false</input_port>
    </Action>
    <Action ID="LetGoOfPart"/>
    <Action ID="PartReport">
      <input_port name="part" type="int" default="0">an integer</input_port>
      <input_port name="when" type="std::string" default="begin">begin | success | aborting | aborted | safe</input_port>
    </Action>
    <Condition ID="DeviceAlive">
      <input_port name="devices" type="std::string" default="left;right;camera">text, or several separated by ';'</input_port>
    </Condition>
    <Condition ID="NoEstop"/>
    <Condition ID="EstimateGood"/>
    <Condition ID="PathClear"/>
    <Condition ID="NotRefused">
      <input_port name="at_rest" type="bool" default="false">true | false</input_port>
    </Condition>
    <Condition ID="SeenSinceRelease"/>
    <Condition ID="WireOffArms"/>
    <Condition ID="WasHalted">
      <input_port name="guard" type="std::string">the name of a ReactiveSequence built before this node (its DeviceAlive and NoEstop children are the guards) (required)</input_port>
    </Condition>
    <Condition ID="PartsTaken"/>
    <!-- FAILURE of the child is RUNNING (py_trees FailureIsRunning): waits until the child succeeds -->
    <Decorator ID="FailureIsRunning"/>
    <SubTree ID="Perceive">
      <input_port name="what">the name of the re-sense: "Perceive", "Re-sense"</input_port>
    </SubTree>
    <SubTree ID="LookAfterRelease">
      <input_port name="what">the name of the look</input_port>
    </SubTree>
    <SubTree ID="FinalLook">
      <input_port name="what">the name of the look</input_port>
    </SubTree>
  </TreeNodesModel>
</root>
