<?xml version="1.0" encoding="UTF-8"?>
<!--
  The Agent Behaviour Manager's behaviour tree (thesis §4.3, docs/design.md §5), in BehaviorTree.CPP v4
  format: open it in Groot2 to view or edit it. The companion loads it onto py_trees at start
  (onboard/bt/loader.py); changing the behaviour is editing this file, not Python.

  `name` attributes give nodes the tags the thesis's console lines use (Codes 5.1-5.9), e.g.
  GoNearToolStation prints "[GoNearStation] Moving near Tool...".
-->
<root BTCPP_format="4" main_tree_to_execute="MainTree">

  <!-- §4.3.1, Fig. 4.3: mission over first; otherwise work while the battery is enough, else recharge. -->
  <BehaviorTree ID="MainTree">
    <ReactiveFallback name="MainTree">
      <ReactiveSequence name="MissionOverSequence">
        <MissionOver/>
        <BackToStation/>
      </ReactiveSequence>
      <ForceRunning name="KeepRunning">
        <ReactiveFallback name="MissionFallback">
          <ReactiveSequence name="WorkSequence">
            <IsBatteryEnough/>
            <ReactiveFallback name="WorkFallback">
              <ForceFailure name="DropToolFirst">
                <SubTree ID="DropToolTree"/>
              </ForceFailure>
              <ReactiveSequence name="BusySequence">
                <Inverter name="NotIdle">
                  <Idle/>
                </Inverter>
                <SubTree ID="PerformTaskTree"/>
              </ReactiveSequence>
            </ReactiveFallback>
          </ReactiveSequence>
          <ReactiveFallback name="RestFallback">
            <IsBatteryFull/>
            <SubTree ID="RechargeTree"/>
          </ReactiveFallback>
        </ReactiveFallback>
      </ForceRunning>
    </ReactiveFallback>
  </BehaviorTree>

  <!-- Fig. 4.4: the first task of the queue chooses the sub-tree. -->
  <BehaviorTree ID="PerformTaskTree">
    <ReactiveFallback name="TaskTypeFallback">
      <ReactiveSequence name="DeliverBranch">
        <IsTaskDeliverTool/>
        <SubTree ID="DeliverToolTree"/>
      </ReactiveSequence>
      <ReactiveSequence name="InspectBranch">
        <IsTaskInspect/>
        <SubTree ID="InspectTree"/>
      </ReactiveSequence>
      <ReactiveSequence name="MonitorBranch">
        <IsTaskMonitor/>
        <SubTree ID="MonitorTree"/>
      </ReactiveSequence>
      <ReactiveSequence name="RechargeBranch">
        <IsTaskRecharge/>
        <SubTree ID="RechargeTree"/>
      </ReactiveSequence>
    </ReactiveFallback>
  </BehaviorTree>

  <!-- §4.3.2, Fig. 4.5: one waypoint per pass, in the planned order; TakeImage ends the task at the last. -->
  <BehaviorTree ID="InspectTree">
    <ReactiveSequence name="InspectSequence">
      <Fallback name="ReachWP">
        <IsNearWP/>
        <GoNearWP/>
      </Fallback>
      <TakeImage/>
    </ReactiveSequence>
  </BehaviorTree>

  <!-- §4.3.3, Fig. 4.6: reach the human, then hold the formation slot and follow; never ends. -->
  <BehaviorTree ID="MonitorTree">
    <ReactiveSequence name="MonitorSequence">
      <Fallback name="ReachHuman">
        <IsNearHuman/>
        <GoNearHuman name="GoNearHumanTarget"/>
      </Fallback>
      <MonitorHumanTarget/>
    </ReactiveSequence>
  </BehaviorTree>

  <!-- §4.3.4, Fig. 4.7: get the tool, reach the human, hand it over with the operator's permission. -->
  <BehaviorTree ID="DeliverToolTree">
    <ReactiveSequence name="DeliverSequence">
      <Fallback name="GetTool">
        <HasTool/>
        <Sequence name="PickSequence">
          <Fallback name="ReachToolStation">
            <IsNearToolStation/>
            <GoNearToolStation name="GoNearStation"/>
          </Fallback>
          <PickTool/>
        </Sequence>
      </Fallback>
      <Fallback name="ReachHuman">
        <IsNearHuman/>
        <GoNearHuman name="GoNearHumanTarget"/>
      </Fallback>
      <DeliverTool/>
    </ReactiveSequence>
  </BehaviorTree>

  <!-- A tool the current task does not need goes back to its station first (also after a refused hand-over). -->
  <BehaviorTree ID="DropToolTree">
    <ReactiveSequence name="DropSequence">
      <NeedToDropTool/>
      <Fallback name="ReachToolStation">
        <IsNearToolStation/>
        <GoNearToolStation name="GoNearStation"/>
      </Fallback>
      <DropTool/>
    </ReactiveSequence>
  </BehaviorTree>

  <!-- Emergency protocol and idle time (§4.3.1): fly to the charging pad, land, charge. Pads are
       shared: GoNearChargingPad waits beside a taken pad (or lands at the parking station
       instead), Recharge lands only once the descent is cleared (docs/companion.md, "Pads"). -->
  <BehaviorTree ID="RechargeTree">
    <ReactiveSequence name="RechargeSequence">
      <Fallback name="ReachPad">
        <IsNearChargingPad/>
        <GoNearChargingPad name="Recharge"/>
      </Fallback>
      <Recharge/>
    </ReactiveSequence>
  </BehaviorTree>

  <!-- Declarations of the custom nodes, so that Groot2 can open and edit the trees. -->
  <TreeNodesModel>
    <!-- ForceRunning returns RUNNING whatever its child returns: the mission tree never ends by itself. -->
    <Decorator ID="ForceRunning"/>
    <Condition ID="MissionOver"/>
    <Condition ID="Idle"/>
    <Condition ID="IsBatteryEnough"/>
    <Condition ID="IsBatteryFull"/>
    <Condition ID="IsTaskMonitor"/>
    <Condition ID="IsTaskInspect"/>
    <Condition ID="IsTaskDeliverTool"/>
    <Condition ID="IsTaskRecharge"/>
    <Condition ID="IsNearWP"/>
    <Condition ID="IsNearHuman"/>
    <Condition ID="IsNearToolStation"/>
    <Condition ID="IsNearChargingPad"/>
    <Condition ID="HasTool"/>
    <Condition ID="NeedToDropTool"/>
    <Action ID="GoNearWP"/>
    <Action ID="GoNearHuman"/>
    <Action ID="GoNearToolStation"/>
    <Action ID="GoNearChargingPad"/>
    <Action ID="TakeImage"/>
    <Action ID="MonitorHumanTarget"/>
    <Action ID="PickTool"/>
    <Action ID="DropTool"/>
    <Action ID="DeliverTool"/>
    <Action ID="Recharge"/>
    <Action ID="BackToStation"/>
  </TreeNodesModel>
</root>
